"""Plan one 7-DoF jerk-limited trajectory and plot it.

Writes a PNG with position, velocity, acceleration and jerk per joint, the limits drawn as
dashed lines, and prints where it wrote it plus a one-line summary.

    python examples/01_otg_position.py [--out out/otg_demo.png]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
from lissom import otg

os.environ.setdefault("MPLBACKEND", "Agg")


def demo_problem() -> otg.Problem:
    """A 7-DoF arm moving from a moving, accelerating state to a target that is still moving.

    Limits are of the order of a KUKA LWR's joints, scaled down (rad, rad/s, rad/s^2, rad/s^3).
    """
    return otg.Problem(
        current_position=[0.0, -0.6, 0.3, 1.2, -0.4, 0.8, 0.0],
        current_velocity=[0.4, 0.0, -0.3, 0.2, 0.0, -0.5, 1.1],
        current_acceleration=[0.0, 0.5, 0.0, -0.8, 0.0, 0.0, 0.3],
        target_position=[1.4, 0.5, -0.9, 0.3, 0.7, -0.6, 1.5],
        target_velocity=[0.0, 0.2, 0.0, 0.0, -0.1, 0.0, 0.0],
        target_acceleration=np.zeros(7),
        max_velocity=[1.0, 1.0, 1.2, 1.2, 1.5, 1.5, 1.5],
        max_acceleration=[2.0, 2.0, 2.5, 2.5, 3.0, 3.0, 3.0],
        max_jerk=[10.0, 10.0, 12.0, 12.0, 15.0, 15.0, 15.0],
    )


def plot(problem: otg.Problem, trajectory: otg.Trajectory, out: Path) -> None:
    import matplotlib.pyplot as plt

    times_s = np.linspace(0.0, trajectory.duration_s, 1001)
    p, v, a, j = trajectory.sample_with_jerk(times_s)
    vmin = problem.min_velocity if problem.min_velocity is not None else -problem.max_velocity
    amin = problem.min_acceleration if problem.min_acceleration is not None else -problem.max_acceleration
    rows = [
        ("position [rad]", p, None, None),
        ("velocity [rad/s]", v, problem.max_velocity, vmin),
        ("acceleration [rad/s²]", a, problem.max_acceleration, amin),
        ("jerk [rad/s³]", j, problem.max_jerk, -problem.max_jerk),
    ]
    n = problem.dofs
    fig, axes = plt.subplots(len(rows), n, figsize=(2.6 * n, 9), sharex=True, squeeze=False)
    for r, (label, values, upper, lower) in enumerate(rows):
        for dof in range(n):
            ax = axes[r, dof]
            ax.plot(times_s, values[:, dof], color="tab:blue", lw=1.4)
            if upper is not None:
                ax.axhline(upper[dof], color="tab:red", ls="--", lw=0.9)
                ax.axhline(lower[dof], color="tab:red", ls="--", lw=0.9)
            else:
                ax.plot([trajectory.duration_s], [problem.target_position[dof]], "o", color="tab:red", ms=4)
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
            if r == 0:
                ax.set_title(f"joint {dof + 1}", fontsize=9)
            if dof == 0:
                ax.set_ylabel(label, fontsize=8)
            if r == len(rows) - 1:
                ax.set_xlabel("time [s]", fontsize=8)
    fig.suptitle(
        f"lissom OTG: {n}-DoF time-synchronized trajectory, {trajectory.duration_s:.4f} s "
        "(dashed: limits; dot: target position)"
    )
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/otg_demo.png"), help="PNG to write")
    args = parser.parse_args(argv)

    problem = demo_problem()
    trajectory = otg.plan(problem)
    plot(problem, trajectory, args.out)

    p, v, a = trajectory.at(trajectory.duration_s)
    final_error = max(
        np.max(np.abs(p - problem.target_position)),
        np.max(np.abs(v - problem.target_velocity)),
        np.max(np.abs(a - problem.target_acceleration)),
    )
    limiting = int(np.argmax(trajectory.independent_min_durations_s))
    print(f"wrote {args.out}")
    print(
        f"7-DoF trajectory: duration {trajectory.duration_s:.6f} s (limited by joint {limiting + 1}), "
        f"final-state error {final_error:.2e}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
