"""Metrics of a run, computed from its log (never from live state).

``metrics(result)`` returns the dict written to ``metrics.json``: the keys the issue asks for
(outcome, hand-over time, suspend/resume/stop counts, robot-human contacts, limit ratios of
the commanded motion, controller step times, tracking error of the estimate, real-time factor,
events) plus comparison figures used by the baselines table (tracking lag, jerk RMS, log
dimensionless jerk).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from lissom.sim.run import GRASP_POINT_ABOVE_CENTER_M, RunResult

__all__ = [
    "commanded_jerk",
    "estimate_lag_s",
    "limit_ratios",
    "log_dimensionless_jerk",
    "metrics",
    "tracking_mask",
]

F64 = npt.NDArray[np.float64]


def tracking_mask(result: RunResult) -> npt.NDArray[np.bool_]:
    """Cycles where the driver is tracking the object (executing one of the tracking
    primitives) and has an estimate."""
    log = result.log
    primitive = np.array(log["primitive"])
    state = np.array(log["state"])
    has_estimate = ~np.isnan(log["target_estimate"][:, 0])
    return (state == "executing") & np.isin(primitive, ["approach", "grasp", "hold"]) & has_estimate


# The tool tracks the object over the last this long before the grasp [s]: from the end of the
# approach to the grasp, the same window for every driver; the tool's lag is searched up to
# TOOL_LAG_MAX_S, which the answer reaching says in ``tracking_lag_s.tool_at_bound``.
TOOL_WINDOW_S = 2.0
TOOL_LAG_MAX_S = 1.5


def tool_tracking_mask(result: RunResult) -> npt.NDArray[np.bool_]:
    """Cycles of the ``TOOL_WINDOW_S`` before the grasp in which the driver executes (none
    without a grasp)."""
    log = result.log
    t = log["t_s"]
    grasps = [e["t_s"] for e in result.events if e["kind"] == "grasp"]
    if not grasps:
        return np.zeros(len(t), dtype=bool)
    t_grasp = grasps[0]
    return (t >= t_grasp - TOOL_WINDOW_S) & (t < t_grasp) & (np.array(log["state"]) == "executing")


def estimate_lag_s(t_s: F64, truth: F64, follower: F64, max_lag_s: float = 1.0) -> float:
    """The delay that best aligns ``follower`` with ``truth`` (both ``(n, 3)`` on the grid
    ``t_s``): the lag minimizing the RMS of ``follower(t) - truth(t - lag)``, each with its
    mean removed so that a constant offset (like the pre-grasp offset) does not count."""
    n = len(t_s)
    if n < 10:
        return math.nan
    dt = float(np.median(np.diff(t_s)))
    best_lag, best_rms = 0.0, math.inf
    for shift in range(int(max_lag_s / dt) + 1):
        a = follower[shift:]
        b = truth[: n - shift]
        if len(a) < 10:
            break
        e = (a - a.mean(axis=0)) - (b - b.mean(axis=0))
        rms = float(np.sqrt((e * e).sum(axis=1).mean()))
        if rms < best_rms:
            best_lag, best_rms = shift * dt, rms
    return best_lag


def log_dimensionless_jerk(t_s: F64, position: F64) -> float:
    """Log dimensionless jerk (velocity-based, Balasubramanian et al. 2015) of a 3-D path
    sampled on a uniform grid: ``-ln((T^3 / v_peak^2) * integral |jerk|^2 dt)``. Closer to
    zero (less negative) is smoother."""
    if len(t_s) < 8:
        return math.nan
    dt = float(np.median(np.diff(t_s)))
    v = np.gradient(position, dt, axis=0)
    jerk = np.gradient(np.gradient(v, dt, axis=0), dt, axis=0)
    speed_peak = float(np.linalg.norm(v, axis=1).max())
    if speed_peak < 1e-6:
        return math.nan
    duration = float(t_s[-1] - t_s[0])
    integral = float((jerk * jerk).sum() * dt)
    dlj = duration**3 / speed_peak**2 * integral
    return -math.log(dlj) if dlj > 0 else math.nan


def commanded_jerk(result: RunResult) -> F64:
    """Jerk of the commanded motion from the commanded accelerations, so that the ratio holds
    for any driver: the mean jerk over each cycle, which a limit-keeping OTG bounds."""
    qdd = result.log["qdd_cmd"]
    if len(qdd) < 2:
        return qdd * 0.0
    return np.vstack(
        [np.zeros((1, qdd.shape[1])), np.diff(qdd, axis=0) / result.scenario.run.control_cycle_s]
    )


def limit_ratios(result: RunResult) -> dict[str, float]:
    """The largest ratio of each commanded quantity to its limit over the run, unrounded (a
    ratio above 1 is a breach however small). ``position`` is the largest excursion from the
    middle of a joint's range as a fraction of its half range (above 1: out of range)."""
    log, lim = result.log, result.limits
    q = log["q_cmd"]
    middle = 0.5 * (lim["position_max"] + lim["position_min"])
    half_range = 0.5 * (lim["position_max"] - lim["position_min"])
    return {
        "position": float(np.max(np.abs(q - middle) / half_range)),
        "velocity": float(np.max(np.abs(log["qd_cmd"]) / lim["velocity_max"])),
        "acceleration": float(np.max(np.abs(log["qdd_cmd"]) / lim["acceleration_max"])),
        "jerk": float(np.max(np.abs(commanded_jerk(result)) / lim["jerk_max"])),
    }


def _percentiles_us(cycle_ns: F64) -> dict[str, float]:
    us = cycle_ns / 1000.0
    return {
        "p50": round(float(np.percentile(us, 50)), 2),
        "p99": round(float(np.percentile(us, 99)), 2),
        "p999": round(float(np.percentile(us, 99.9)), 2),
        "max": round(float(us.max()), 2),
    }


def _controller_step_us(result: RunResult) -> dict[str, float] | None:
    ns = result.controller_step_ns
    if ns is None:
        return None
    ns = ns[~np.isnan(ns)]
    return _percentiles_us(ns) if len(ns) else None


def metrics(result: RunResult) -> dict[str, Any]:
    """The metrics of one run (see the module docs)."""
    log = result.log
    t = log["t_s"]
    ratio = limit_ratios(result)
    jerk = commanded_jerk(result)
    mask = tracking_mask(result)
    truth = log["target_truth"]
    est = log["target_estimate"]
    if mask.any():
        err = np.linalg.norm(est[mask] - truth[mask], axis=1)
        tracking = {"rms": round(float(np.sqrt((err**2).mean())), 5), "max": round(float(err.max()), 5)}
        raw = log["target_measurement"]
        have = mask & ~np.isnan(raw[:, 0])
        lag_est = estimate_lag_s(t[mask], truth[mask], est[mask])
        raw_err = np.linalg.norm(raw[have] - truth[have], axis=1) if have.any() else np.array([math.nan])
    else:
        tracking = {"rms": None, "max": None}
        lag_est = math.nan
        raw_err = np.array([math.nan])
    # The tool against the object's grasp point, over the window where it tracks it; each with
    # its mean removed so that the constant offset between them (the grasp geometry) does not
    # count.
    window = tool_tracking_mask(result)
    if window.sum() >= 10:
        tool = log["tcp_meas"][window]
        grasp_truth = truth[window] + np.array([0.0, 0.0, GRASP_POINT_ABOVE_CENTER_M])
        lag_tool = estimate_lag_s(t[window], grasp_truth, tool, max_lag_s=TOOL_LAG_MAX_S)
        tool_err = np.linalg.norm(
            (tool - tool.mean(axis=0)) - (grasp_truth - grasp_truth.mean(axis=0)), axis=1
        )
    else:
        lag_tool = math.nan
        tool_err = np.array([math.nan])
    events = result.events
    counts = {k: sum(1 for e in events if e["kind"] == k) for k in ("suspend", "resume", "stop")}
    end = len(t) if result.handover_time_s is None else int(np.searchsorted(t, result.handover_time_s)) + 1
    motion = slice(0, max(end, 2))
    jerk_rms = float(np.sqrt((jerk[motion] ** 2).mean()))
    ldlj = log_dimensionless_jerk(t[motion], log["tcp_meas"][motion])

    def rms(x: F64) -> float:
        x = x[~np.isnan(x)]
        return float(np.sqrt((x**2).mean())) if len(x) else math.nan

    def clean(x: float) -> float | None:
        return None if x is None or not math.isfinite(x) else round(float(x), 4)

    return {
        "scenario": result.scenario.name,
        "driver": result.driver_name,
        "seed": result.scenario.run.seed,
        "outcome": result.outcome,
        "handover_time_s": clean(result.handover_time_s) if result.handover_time_s is not None else None,
        "suspend_count": counts["suspend"],
        "resume_count": counts["resume"],
        "stop_count": counts["stop"],
        "robot_human_contacts": result.contacts,
        "robot_human_contact_steps": result.contact_steps,
        "min_human_distance_m": clean(float(np.min(log["min_human_distance_m"]))),
        "max_limit_ratio": ratio,
        "cycle_us": _percentiles_us(result.cycle_ns),
        # The same steps in CPU time of the simulating thread: without the time the OS gave to
        # other processes meanwhile (the wall-clock spikes on a loaded machine).
        "cycle_cpu_us": _percentiles_us(result.cycle_cpu_ns),
        # The Rust controller's own share of each driver step (``cycle_us``): the time inside
        # ``Controller::step``, without the Python around it; None for Python drivers.
        "controller_step_us": _controller_step_us(result),
        "tracking_error_m": tracking,
        "raw_measurement_error_m": {"rms": clean(rms(raw_err))},
        "tool_tracking_error_m": {"rms": clean(rms(tool_err))},
        "tracking_lag_s": {
            "tool": clean(lag_tool),
            "tool_at_bound": bool(math.isfinite(lag_tool) and lag_tool >= TOOL_LAG_MAX_S - 0.011),
            "estimate": clean(lag_est),
        },
        "joint_jerk_rms_rad_s3": clean(jerk_rms),
        "log_dimensionless_jerk": clean(ldlj),
        "realtime_factor": round(result.simulated_s / result.wall_s, 2) if result.wall_s > 0 else None,
        "simulated_s": round(result.simulated_s, 3),
        "wall_s": round(result.wall_s, 3),
        "vision": result.vision_counts,
        "events": events,
    }
