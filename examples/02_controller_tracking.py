"""Track a moving object with the reactive controller (mode 1) from a noisy 20 Hz stream.

The object moves on a slow circle in front of the LWR-IV; a simulated camera sees it every
50 ms, 40 ms late, with 4 mm noise. A perfect robot follows every command. Prints one line:
the tracking error after the arm has caught up, and the largest joint speed as a fraction of
its limit.

    .venv/bin/python examples/02_controller_tracking.py
"""

from __future__ import annotations

import numpy as np
from lissom import robot
from lissom.controller import Controller, ControllerConfig, Human, Observation


def object_at(t: float) -> np.ndarray:
    return np.array([-0.55 + 0.08 * np.cos(0.6 * t), -0.1 + 0.12 * np.sin(0.6 * t), 0.5])


def main() -> None:
    arm = robot.lwr4()
    q0 = np.array([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0])
    cycle_s = 0.01
    ctl = Controller(ControllerConfig(robot=arm, q0=q0, cycle_s=cycle_s, measurement_noise_m=0.004))
    ctl.track()
    person = Human(
        t_s=0.0,
        head=[-1.5, 0.0, 1.6],
        gaze=[1.0, 0.0, -0.4],
        shoulder=[-1.5, -0.2, 1.4],
        capsules=[([-1.5, 0, 0.9], [-1.5, 0, 1.4], 0.17)],
        looking=True,
    )
    rng = np.random.default_rng(0)
    q, qd = q0.copy(), np.zeros(7)
    vmax = np.array(ctl._native.config()["velocity_max_rad_s"])
    errors, speed_ratio, step_us = [], 0.0, []
    for k in range(1500):
        t = k * cycle_s
        vision = []
        if k % 5 == 0:
            t_capture = t - 0.04
            vision = [(t_capture, object_at(t_capture) + rng.normal(0.0, 0.004, 3))]
        person.t_s = t
        cmd = ctl.step(Observation(t_s=t, q=q, qd=qd, vision=vision, human=person))
        q, qd = cmd.q, cmd.qd
        speed_ratio = max(speed_ratio, float(np.max(np.abs(qd) / vmax)))
        step_us.append(cmd.step_ns / 1e3)
        if t >= 5.0:
            tool = arm.fk(q)[:3, 3]
            errors.append(np.linalg.norm(tool - object_at(t + cycle_s)))
    print(
        f"tracked 15 s at 20 Hz: error after 5 s mean {1e3 * np.mean(errors):.1f} mm, "
        f"max {1e3 * np.max(errors):.1f} mm; peak joint speed {100 * speed_ratio:.0f}% of limit; "
        f"state {ctl.state}, step p50 {np.median(step_us):.1f} us"
    )


if __name__ == "__main__":
    main()
