# ruff: noqa: E501  (the Markdown templates read better unwrapped)
"""Where a simulated control cycle goes: the Rust ``Controller::step``, the Python adapter around
it, the rest of the simulation; and the Rust step against Ruckig's 7-DoF ``calculate``, all in
one process.

Runs the default hand-over scenario (``lissom handover`` without ``--scenario``:
``lissom.sim.scenario.Scenario()``) headless, without video, with the ``lissom`` driver:

* ``--runs`` plain runs for the real-time factor (simulated seconds per wall second of
  :func:`lissom.sim.run.simulate`, and per CPU second of the simulating thread, which leaves out
  the time the OS gave to other processes on this shared machine);
* ``--split-runs`` instrumented runs for the per-cycle split (timing wrappers add about 1 us
  per cycle):
  ``native_step`` is ``ControllerCommand.step_ns`` (``Instant`` around ``Controller::step`` in the
  binding); ``adapter`` is the Python around it: the person's conversion
  (``ControllerDriver._human``), the ``lissom.controller.Controller.step`` call less the native
  step (observation read, command built) and ``_translate_events``; ``task`` is the rest of the
  driver's step (task logic, observation and command dataclasses); ``simulation`` is the rest
  of the cycle (person, camera, physics substeps, grasp check, log), the time between two driver
  steps less the driver step;
* as many instrumented runs, alternating with those, with the conversions ``Controller.step`` made before the binding
  read arrays in place (every vector through ``.tolist()``, the person through
  ``Human.as_dict()``), for the adapter's cost side by side with today's;
* MuJoCo alone: the same number of ``mj_step`` calls on the same scene, for reference;
* Ruckig: ``Ruckig(7, 0.01).calculate`` on random 7-DoF states (non-zero start and target
  velocities and accelerations, LWR-IV-like limits), timed with ``perf_counter_ns`` around the
  Python call (pybind11's call included), and its own C++ ``calculation_duration``, in chunks
  interleaved with the simulation runs so that load from other processes hits both alike. The
  ratio compares the native step over every cycle of the plain runs with it.

Writes ``DIR/{setup.md,summary.md}`` (DIR defaults to bench/runs/<date>-controller-step) and
prints the summary.

    .venv/bin/python bench/controller_overhead.py --runs 5 --ruckig 20000 --split-runs 2
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import lissom
import mujoco
import numpy as np
import ruckig
from lissom import controller as lc
from lissom.robot import lwr4
from lissom.sim.drivers import Command, ControllerDriver, Observation
from lissom.sim.run import simulate
from lissom.sim.scenario import Scenario
from lissom.sim.scene import TCP_FROM_FLANGE_M

ROOT = Path(__file__).resolve().parent.parent


def _git() -> str:
    def git(*a: str) -> str:
        return subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True).stdout.strip()

    dirty = git("status", "--porcelain", "--", ".", ":!bench/runs")
    return git("rev-parse", "--short", "HEAD") + (" (with uncommitted changes)" if dirty else "")


def _cpu() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


class TimedDriver:
    """The ``lissom`` driver with timing wrappers around the adapter's parts (see the module
    docs). Times are per driver step, in ns."""

    def __init__(self, cycle_s: float, *, old_conversion: bool = False) -> None:
        self.inner = ControllerDriver(lwr4(), cycle_s=cycle_s, tcp_from_flange_m=TCP_FROM_FLANGE_M)
        self.name = self.inner.name
        self.q_home = self.inner.q_home
        self.rows: list[tuple[int, int, int, int, int]] = []
        self._cycle_start: int | None = None
        self._part = {"human": 0, "call": 0, "events": 0, "native": 0}
        clock = time.perf_counter_ns
        part = self._part
        human, translate = self.inner._human, self.inner._translate_events
        ctl = self.inner.controller
        ctl_step = ctl.step
        if old_conversion:
            ctl_step = lambda o: _old_step(ctl, o)  # noqa: E731

        def timed_human(obs: Observation) -> Any:
            t0 = clock()
            h = human(obs)
            part["human"] = clock() - t0
            return h

        def timed_step(o: lc.Observation) -> lc.ControllerCommand:
            t0 = clock()
            cmd = ctl_step(o)
            part["call"] = clock() - t0
            part["native"] = cmd.step_ns
            return cmd

        def timed_events(t_s: float, cmd: lc.ControllerCommand) -> list[tuple[str, str]]:
            t0 = clock()
            out = translate(t_s, cmd)
            part["events"] = clock() - t0
            return out

        self.inner._human = timed_human  # type: ignore[method-assign]
        ctl.step = timed_step  # type: ignore[method-assign]
        self.inner._translate_events = timed_events  # type: ignore[method-assign]

    def step(self, obs: Observation) -> Command:
        clock = time.perf_counter_ns
        t0 = clock()
        # The time since the last step's start is the whole previous cycle.
        whole = 0 if self._cycle_start is None else t0 - self._cycle_start
        self._cycle_start = t0
        for k in self._part:
            self._part[k] = 0
        cmd = self.inner.step(obs)
        driver = clock() - t0
        p = self._part
        adapter = p["human"] + (p["call"] - p["native"]) + p["events"]
        self.rows.append((whole, driver, p["native"], adapter, driver - p["native"] - adapter))
        return cmd


def _old_step(ctl: lc.Controller, o: lc.Observation) -> lc.ControllerCommand:
    """``Controller.step`` as it was before the binding read arrays in place."""
    return ctl._native.step(
        o.t_s,
        np.asarray(o.q, float).tolist(),
        np.asarray(o.qd, float).tolist(),
        tau_ext=None if o.tau_ext is None else np.asarray(o.tau_ext, float).tolist(),
        vision=[(float(t), np.asarray(p, float).tolist()) for t, p in o.vision],
        human=None if o.human is None else o.human.as_dict(),  # type: ignore[union-attr]
        new_plan=o.new_plan,
        plan_t1_s=o.plan_t1_s,
        object_in_base=None if o.object_in_base is None else np.asarray(o.object_in_base, float),
    )


def ruckig_times(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    vmax = np.radians([110, 110, 128, 128, 204, 184, 184])
    amax, jmax = vmax / 0.4, vmax / 0.04
    otg = ruckig.Ruckig(7, 0.01)
    traj = ruckig.Trajectory(7)
    out = ruckig.OutputParameter(7)
    calc, upd = [], []
    clock = time.perf_counter_ns
    for _ in range(n):
        inp = ruckig.InputParameter(7)
        inp.current_position = rng.uniform(-1.5, 1.5, 7).tolist()
        inp.current_velocity = (rng.uniform(-0.5, 0.5, 7) * vmax).tolist()
        inp.current_acceleration = (rng.uniform(-0.5, 0.5, 7) * amax).tolist()
        inp.target_position = rng.uniform(-1.5, 1.5, 7).tolist()
        inp.target_velocity = (rng.uniform(-0.3, 0.3, 7) * vmax).tolist()
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = vmax.tolist(), amax.tolist(), jmax.tolist()
        t0 = clock()
        result = otg.calculate(inp, traj)
        t1 = clock()
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            continue
        calc.append(t1 - t0)
        otg.reset()
        otg.update(inp, out)
        upd.append(out.calculation_duration * 1e3)
    return np.array(calc, float), np.array(upd, float)


def mujoco_alone_s(result: Any, n_cycles: int, substeps: int) -> float:
    """Wall seconds of ``n_cycles * substeps`` bare ``mj_step`` calls on the run's scene."""
    model, data = result.scene.model, result.scene.data
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    t0 = time.perf_counter()
    for _ in range(n_cycles * substeps):
        mujoco.mj_step(model, data)
    return time.perf_counter() - t0


def q(x: np.ndarray) -> tuple[float, float, float]:
    """p50, p99, p99.9 in us."""
    return tuple(float(v) / 1e3 for v in np.percentile(x, [50, 99, 99.9]))  # type: ignore[return-value]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="plain simulations for the real-time factor")
    ap.add_argument("--ruckig", type=int, default=20000, help="Ruckig calculate calls in all")
    ap.add_argument("--split-runs", type=int, default=2, help="instrumented runs of each conversion")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    out = args.out or ROOT / "bench" / "runs" / f"{dt.date.today().isoformat()}-controller-step"
    out.mkdir(parents=True, exist_ok=True)
    scenario = Scenario()
    run = scenario.run
    substeps = round(run.control_cycle_s / run.physics_step_s)
    rng = np.random.default_rng(0)
    load_before = os.getloadavg()[0]

    simulate(scenario, "lissom")  # warm-up: imports, model compile, caches
    ruckig_times(500, rng)
    plain, native, calc, upd = [], [], [], []
    chunk = max(1, args.ruckig // max(1, args.runs))
    for _ in range(args.runs):
        r = simulate(scenario, "lissom")
        plain.append(r)
        native.append(r.controller_step_ns)
        c, u = ruckig_times(chunk, rng)
        calc.append(c)
        upd.append(u)
    # New and former conversions alternate, so that load from other processes hits both alike.
    split_rows: list[tuple[int, int, int, int, int]] = []
    old_rows: list[tuple[int, int, int, int, int]] = []
    instrumented = []
    for _ in range(args.split_runs):
        for old, rows_out in ((False, split_rows), (True, old_rows)):
            timed = TimedDriver(run.control_cycle_s, old_conversion=old)
            instrumented.append(simulate(scenario, timed))
            rows_out.extend(timed.rows[1:])  # the first cycle has no previous one
    mujoco_s = mujoco_alone_s(plain[-1], len(plain[-1].cycle_ns), substeps)
    load_after = os.getloadavg()[0]

    step_ns = np.concatenate(native)
    calc_ns, upd_ns = np.concatenate(calc), np.concatenate(upd)
    rows = np.array(split_rows, float)
    whole, driver, nat, adapter, task = rows.T
    simulation = whole - driver
    rtf = np.array([r.simulated_s / r.wall_s for r in plain])
    rtf_cpu = np.array([r.simulated_s / r.cpu_s for r in plain])
    mujoco_rtf = plain[-1].simulated_s / mujoco_s
    outcomes = sorted({(r.outcome, r.handover_time_s) for r in plain + instrumented})
    adapter_old = np.array(old_rows, float)[:, 3]

    s50, s99, s999 = q(step_ns)
    c50, c99, c999 = q(calc_ns)
    u50, u99, u999 = q(upd_ns)
    lines = [
        "# Controller step time and the simulated cycle's split: default scenario, driver `lissom`",
        "",
        f"Outcomes (outcome, hand-over time) of all runs: {outcomes}.",
        "",
        "## Real-time factor (headless, no video)",
        "",
        "| | min | median | max |",
        "|---|---|---|---|",
        f"| simulated s / wall s ({args.runs} runs) | {rtf.min():.1f} | {np.median(rtf):.1f} | {rtf.max():.1f} |",
        f"| simulated s / CPU s of the thread | {rtf_cpu.min():.1f} | {np.median(rtf_cpu):.1f} | {rtf_cpu.max():.1f} |",
        f"| MuJoCo alone (bare `mj_step`, same scene and step count) | | {mujoco_rtf:.1f} | |",
        "",
        f"## Per-cycle split ({args.split_runs} instrumented runs, {len(rows)} cycles) [us]",
        "",
        "| part | p50 | p99 | p99.9 | mean |",
        "|---|---|---|---|---|",
    ]
    for name, x in [
        ("native `Controller::step`", nat),
        ("Python adapter around it", adapter),
        ("  the same with the former conversions (tolist, as_dict)", adapter_old),
        ("rest of the driver step (task layer)", task),
        ("driver step (`cycle_us`)", driver),
        ("rest of the simulation", simulation),
        ("whole cycle", whole),
    ]:
        p50, p99, p999 = q(x)
        lines.append(f"| {name} | {p50:.1f} | {p99:.1f} | {p999:.1f} | {x.mean() / 1e3:.1f} |")
    lines += [
        "",
        "## Rust step against Ruckig 7-DoF calculate (same process, interleaved) [us]",
        "",
        "| series | calls | p50 | p99 | p99.9 |",
        "|---|---|---|---|---|",
        f"| `Controller::step` (every cycle of the plain runs) | {len(step_ns)} | {s50:.2f} | {s99:.2f} | {s999:.2f} |",
        f"| Ruckig `calculate` (Python call) | {len(calc_ns)} | {c50:.2f} | {c99:.2f} | {c999:.2f} |",
        f"| Ruckig `calculation_duration` (C++-timed) | {len(upd_ns)} | {u50:.2f} | {u99:.2f} | {u999:.2f} |",
        "",
        f"step p99 / Ruckig calculate p99 = **{s99 / c99:.2f}** (target: at most 2); p50 ratio {s50 / c50:.2f}; "
        f"against the C++-timed calculation p99: {s99 / u99:.2f}.",
        "",
        f"Load average (1 min) {load_before:.1f} before, {load_after:.1f} after, on 2 shared cores.",
    ]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    setup = [
        "# Setup",
        "",
        f"- date: {dt.datetime.now(dt.UTC).isoformat(timespec='seconds')}",
        f"- machine: {platform.machine()}, {os.cpu_count()} cores ({_cpu()}), shared with other engineers",
        f"- python {platform.python_version()}, numpy {np.__version__}, mujoco {mujoco.__version__}, "
        f"lissom {lissom.__version__}, ruckig {getattr(ruckig, '__version__', 'unknown')}",
        f"- git: {_git()}",
        "- build: `make build` (`maturin develop --release`)",
        f"- command: `nice .venv/bin/python bench/controller_overhead.py --runs {args.runs} --ruckig {args.ruckig} --split-runs {args.split_runs}`",
        "- scenario: `lissom.sim.scenario.Scenario()` (the default of `lissom handover`), driver `lissom`",
    ]
    (out / "setup.md").write_text("\n".join(setup) + "\n")
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
