"""Per-call timing of FK, Jacobian and IK: lissom.robot vs Pinocchio, in the same process.

Usage: .venv/bin/python bench/kinematics_bench.py [--calls N] [--ik-poses N] [--out DIR]

Both libraries are called from Python on the same configurations (seeded), so the numbers
include the Python call overhead of each binding. Pinocchio's IK is the damped least-squares
loop of its documentation (log6 error, frame Jacobian in LOCAL, Jlog6, integrate), written in
Python; lissom's IK runs the whole loop in Rust. Writes setup.md, raw.csv and summary.md to
bench/runs/<date>-kinematics/ (or --out).
"""

from __future__ import annotations

import argparse
import csv
import datetime
import platform
import subprocess
import time
from pathlib import Path

import lissom
import numpy as np
import pinocchio as pin
from lissom import robot


def time_per_call(fn, args_list, repeats: int = 5) -> list[float]:
    """Seconds per call for each of `repeats` passes over `args_list` (best pass is reported)."""
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for args in args_list:
            fn(*args)
        out.append((time.perf_counter() - t0) / len(args_list))
    return out


def pinocchio_ik(model, data, frame, target: pin.SE3, q0: np.ndarray, limits) -> tuple[np.ndarray, int, bool]:
    """The DLS loop from Pinocchio's IK example, to 1e-6 m / 1e-5 rad, with clamping."""
    q = q0.copy()
    damp = 1e-12
    for it in range(1, 201):
        pin.framesForwardKinematics(model, data, q)
        current = data.oMf[frame]
        err = pin.log6(current.actInv(target)).vector
        if np.linalg.norm(err[:3]) < 1e-8 and np.linalg.norm(err[3:]) < 1e-7:
            return q, it, True
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)
        jac = -np.dot(pin.Jlog6(current.actInv(target)), jac)
        v = -jac.T.dot(np.linalg.solve(jac.dot(jac.T) + damp * np.eye(6), err))
        q = np.clip(pin.integrate(model, q, v), limits[0], limits[1])
    return q, 200, False


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--ik-poses", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    today = datetime.date.today().isoformat()
    out = args.out or Path(__file__).parent / "runs" / f"{today}-kinematics"
    out.mkdir(parents=True, exist_ok=True)

    arm = robot.lwr4()
    model = pin.buildModelFromXML(arm.urdf())
    data = model.createData()
    frame = model.getFrameId("lwr4_flange")
    limits = arm.joint_limits
    lo, hi = limits["position_min"], limits["position_max"]
    rng = np.random.default_rng(7)
    qs = rng.uniform(lo, hi, size=(args.calls, 7))
    q_args = [(q,) for q in qs]

    def pin_fk(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[frame].homogeneous

    def pin_jac(q):
        return pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)

    rows = []

    def record(op: str, library: str, passes: list[float], calls: int, note: str = "") -> None:
        for k, t in enumerate(passes):
            rows.append(
                {
                    "operation": op,
                    "library": library,
                    "pass": k,
                    "calls": calls,
                    "us_per_call": t * 1e6,
                    "note": note,
                }
            )

    record("fk", "lissom", time_per_call(arm.fk, q_args), len(q_args))
    record("fk", "pinocchio", time_per_call(pin_fk, q_args), len(q_args))
    record("jacobian", "lissom", time_per_call(arm.jacobian, q_args), len(q_args))
    record("jacobian", "pinocchio", time_per_call(pin_jac, q_args), len(q_args))

    # IK: random reachable poses, seeds perturbed by up to 0.3 rad.
    q_true = rng.uniform(lo, hi, size=(args.ik_poses, 7))
    seeds = q_true + rng.uniform(-0.3, 0.3, size=q_true.shape)
    targets = [arm.fk(q) for q in q_true]
    successes = {"lissom": 0, "pinocchio": 0}
    iterations = {"lissom": [], "pinocchio": []}
    t_lissom = []
    for target, seed in zip(targets, seeds, strict=True):
        t0 = time.perf_counter()
        try:
            _, info = arm.ik(target, seed, return_info=True)
            ok = True
        except lissom.IkError:
            ok = False
        t_lissom.append(time.perf_counter() - t0)
        if ok:
            successes["lissom"] += 1
            iterations["lissom"].append(info.iterations)
    t_pin = []
    for target, seed in zip(targets, seeds, strict=True):
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        t0 = time.perf_counter()
        _, its, ok = pinocchio_ik(model, data, frame, goal, seed, (lo, hi))
        t_pin.append(time.perf_counter() - t0)
        if ok:
            successes["pinocchio"] += 1
            iterations["pinocchio"].append(its)
    for lib, times in [("lissom", t_lissom), ("pinocchio", t_pin)]:
        for k, t in enumerate(times):
            rows.append(
                {"operation": "ik", "library": lib, "pass": k, "calls": 1, "us_per_call": t * 1e6, "note": ""}
            )

    with open(out / "raw.csv", "w", newline="") as f:
        writer = csv.DictWriter(
            f, fieldnames=["operation", "library", "pass", "calls", "us_per_call", "note"]
        )
        writer.writeheader()
        writer.writerows(rows)

    def summary_of(op: str, lib: str) -> str:
        values = np.array([r["us_per_call"] for r in rows if r["operation"] == op and r["library"] == lib])
        if op == "ik":
            return (
                f"median {np.median(values):.1f}, p99 {np.percentile(values, 99):.1f}, max {values.max():.1f}"
            )
        return f"best of {len(values)} passes {values.min():.2f} (median pass {np.median(values):.2f})"

    lines = [
        f"# Kinematics benchmark, {today}",
        "",
        "KUKA LWR-IV, 7 DoF. Times in microseconds per call from Python (both libraries pay a",
        "Python call). Command: `.venv/bin/python bench/kinematics_bench.py "
        f"--calls {args.calls} --ik-poses {args.ik_poses}`.",
        "",
        "| operation | lissom [us] | Pinocchio 4.1.0 [us] |",
        "|---|---|---|",
    ]
    for op in ["fk", "jacobian", "ik"]:
        lines.append(f"| {op} | {summary_of(op, 'lissom')} | {summary_of(op, 'pinocchio')} |")
    lines += [
        "",
        f"IK over {args.ik_poses} random reachable poses (seeds perturbed by up to 0.3 rad per joint):",
        f"lissom success {successes['lissom']}/{args.ik_poses}, mean iterations "
        f"{np.mean(iterations['lissom']):.2f}; Pinocchio-example DLS (Python loop) success "
        f"{successes['pinocchio']}/{args.ik_poses}, mean iterations {np.mean(iterations['pinocchio']):.2f}.",
        "",
        "The Pinocchio IK is its documentation's DLS loop run in Python (one FK, one Jacobian and",
        "one 6x6 solve per iteration through the bindings), so it measures Pinocchio as most Python",
        "users would call it, not Pinocchio's C++ speed. FK and Jacobian are single binding calls",
        "on both sides.",
    ]
    (out / "summary.md").write_text("\n".join(lines) + "\n")

    def cmd(c: list[str]) -> str:
        try:
            return subprocess.run(c, capture_output=True, text=True, check=False).stdout.strip()
        except OSError:
            return "n/a"

    cpu = next(
        (ln.split(":", 1)[1].strip() for ln in cmd(["lscpu"]).splitlines() if ln.startswith("Model name")),
        "n/a",
    )
    setup = [
        f"# Setup, {today}",
        "",
        f"* CPU: {cpu}, {cmd(['nproc'])} cores (shared with other builds; numbers are upper bounds)",
        f"* OS: {platform.platform()}",
        f"* Python {platform.python_version()}, numpy {np.__version__}, pin {pin.__version__}, "
        f"lissom {lissom.__version__}",
        f"* rustc: {cmd(['rustc', '--version'])}; lissom built with `maturin develop --release`",
        f"* git: {cmd(['git', 'rev-parse', '--short', 'HEAD'])} (+ uncommitted work)",
        "* FK/Jacobian: the same seeded random configurations inside the limits for both libraries;"
        " 5 passes, the best pass is reported.",
        "* IK: each pose solved once by each library; per-solve wall time.",
    ]
    (out / "setup.md").write_text("\n".join(setup) + "\n")
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
