"""PNG plots of a hand-over run, from its log.

Each function draws one figure and returns it, with every line labelled, so that a test can
check which series a plot has: :func:`joint_figure` (position, velocity, acceleration and jerk
per joint with the limits dashed, like the paper's figures 11 and 12), :func:`timeline_figure`
(supervisor states and events over the tool position, like figure 13), :func:`target_figure`
(object truth, vision measurements and the estimate, like figure 10) and
:func:`distance_figure` (distance from the arm to the person).
"""

from __future__ import annotations

import os
from typing import Any

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from lissom.sim.run import RunResult  # noqa: E402

__all__ = ["STATE_COLORS", "distance_figure", "joint_figure", "target_figure", "timeline_figure"]

STATE_COLORS = {
    "waiting": "#bbbbbb",
    "executing": "#4caf50",
    "suspended": "#ffb300",
    "stopped": "#e53935",
    "done": "#1e88e5",
    "aborted": "#8e24aa",
}
_EVENT_STYLE = {
    "suspend": ("#ffb300", "--"),
    "resume": ("#4caf50", "--"),
    "stop": ("#e53935", "-"),
    "grasp": ("#1e88e5", "-"),
    "release": ("#1e88e5", ":"),
    "contact": ("#000000", "-"),
    "abort": ("#8e24aa", "-"),
}


def joint_figure(result: RunResult) -> Figure:
    """Commanded (solid) and measured (thin) joint motion with the limits (dashed)."""
    log, lim = result.log, result.limits
    t = log["t_s"]
    rows = [
        ("q_cmd", "q_meas", "position [rad]", ("position_min", "position_max")),
        ("qd_cmd", "qd_meas", "velocity [rad/s]", ("velocity_max",)),
        ("qdd_cmd", "qdd_meas", "acceleration [rad/s²]", ("acceleration_max",)),
        ("jerk_cmd", None, "jerk [rad/s³]", ("jerk_max",)),
    ]
    fig, axes = plt.subplots(4, 1, figsize=(11, 11), sharex=True)
    colors = plt.get_cmap("tab10").colors
    for ax, (cmd_key, meas_key, label, limit_keys) in zip(axes, rows, strict=True):
        for j in range(log[cmd_key].shape[1]):
            c = colors[j % len(colors)]
            ax.plot(t, log[cmd_key][:, j], color=c, lw=1.3, label=f"joint {j + 1} commanded")
            if meas_key is not None:
                ax.plot(t, log[meas_key][:, j], color=c, lw=0.6, alpha=0.6, label=f"joint {j + 1} measured")
            for k in limit_keys:
                values = lim[k]
                ax.axhline(values[j], color=c, lw=0.7, ls="--", label=f"joint {j + 1} {k}")
                if len(limit_keys) == 1:
                    ax.axhline(-values[j], color=c, lw=0.7, ls="--", label=f"joint {j + 1} -{k}")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], color=colors[j], lw=1.5) for j in range(7)]
    axes[0].legend(handles, [f"joint {j + 1}" for j in range(7)], ncol=7, fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(
        f"{result.scenario.name} / {result.driver_name}: joint motion "
        "(solid commanded, thin measured, dashed limits)"
    )
    fig.tight_layout()
    return fig


def _state_spans(t: np.ndarray, states: list[str]) -> list[tuple[float, float, str]]:
    spans: list[tuple[float, float, str]] = []
    if not states:
        return spans
    start = 0
    for k in range(1, len(states) + 1):
        if k == len(states) or states[k] != states[start]:
            end_t = t[k] if k < len(states) else t[-1]
            spans.append((float(t[start]), float(end_t), states[start]))
            start = k
    return spans


def _band(ax: Any, t: np.ndarray, values: list[str], y0: float, y1: float, colors: dict[str, Any]) -> None:
    """Spans of ``values`` as colored bands between ``y0`` and ``y1``, labeled where wide."""
    total = max(float(t[-1]), 1e-9)
    for start, end, value in _state_spans(t, values):
        ax.axvspan(start, end, ymin=y0, ymax=y1, color=colors[value])
        if end - start > 0.04 * total and value:
            ax.text(0.5 * (start + end), 0.5 * (y0 + y1), value, ha="center", va="center", fontsize=7)


def timeline_figure(result: RunResult) -> Figure:
    """The paper's figure 13 for a run: bands of the supervisor state, the task phase and the
    active primitive's mode in its task frame; the speed factor and the cost at the tool; the
    tool position (x, y, z in the robot base frame) against the object's, with the events."""
    log = result.log
    t = log["t_s"]
    fig, (ax_state, ax_law, ax_pos) = plt.subplots(
        3, 1, figsize=(11, 8), sharex=True, gridspec_kw={"height_ratios": [1.4, 1, 3]}
    )
    for start, end, state in _state_spans(t, log["state"]):
        ax_pos.axvspan(start, end, color=STATE_COLORS.get(state, "#999999"), alpha=0.12)
    pastel = plt.get_cmap("Pastel1").colors
    phases = sorted(set(log["primitive"]))
    frames = log.get("frame") or [""] * len(log["mode"])
    modes = [f"{m} ({f})" if f else m for m, f in zip(log["mode"], frames, strict=True)]
    mode_names = sorted(set(modes))
    _band(
        ax_state, t, log["state"], 2 / 3, 1.0, {s: STATE_COLORS.get(s, "#999999") for s in set(log["state"])}
    )
    _band(
        ax_state,
        t,
        log["primitive"],
        1 / 3,
        2 / 3,
        {p: pastel[phases.index(p) % len(pastel)] for p in phases},
    )
    set2 = plt.get_cmap("Set3").colors
    _band(ax_state, t, modes, 0.0, 1 / 3, {m: set2[mode_names.index(m) % len(set2)] for m in mode_names})
    ax_state.set_yticks([1 / 6, 0.5, 5 / 6], ["mode (frame)", "task phase", "state"])
    ax_state.set_ylim(0, 1)
    if "speed_factor" in log:
        ax_law.plot(t, log["speed_factor"], lw=1.2, label="speed factor ds/dt")
        ax_law.plot(t, log["cost"], lw=1.0, label="cost at the tool")
        ax_law.set_ylim(-0.05, 1.05)
        ax_law.legend(fontsize=8, loc="upper right")
    ax_law.grid(alpha=0.3)
    for axis, name in enumerate("xyz"):
        ax_pos.plot(t, log["tcp_meas"][:, axis], lw=1.4, label=f"tool {name}")
        ax_pos.plot(
            t,
            log["target_truth"][:, axis],
            lw=0.8,
            ls="--",
            color="k",
            alpha=0.5,
            label=f"object {name}" if axis == 0 else f"_object {name}",
        )
    for e in result.events:
        style = _EVENT_STYLE.get(e["kind"])
        if style is not None:
            ax_pos.axvline(e["t_s"], color=style[0], ls=style[1], lw=1.0, label=f"_{e['kind']}")
            ax_pos.text(e["t_s"], ax_pos.get_ylim()[1], e["kind"], rotation=90, va="top", fontsize=7)
    ax_pos.set_ylabel("position in the robot base frame [m]")
    ax_pos.set_xlabel("time [s]")
    ax_pos.grid(alpha=0.3)
    ax_pos.legend(fontsize=8, loc="lower right", ncol=4)
    fig.suptitle(f"{result.scenario.name} / {result.driver_name}: supervisor, primitives and tool position")
    fig.tight_layout()
    return fig


def target_figure(result: RunResult) -> Figure:
    """Per axis: the object's true position, the vision measurements and the estimate."""
    log = result.log
    t = log["t_s"]
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    for axis, (ax, name) in enumerate(zip(axes, "xyz", strict=True)):
        ax.plot(t, log["target_truth"][:, axis], color="k", ls="--", lw=1.2, label="truth")
        meas = log["target_measurement"][:, axis]
        have = ~np.isnan(meas)
        ax.plot(t[have], meas[have], ".", color="#2e7d32", ms=3, label="measurement")
        ax.plot(t, log["target_estimate"][:, axis], color="#c62828", lw=1.2, label="estimate")
        for start, end in result.scenario.vision.dropouts:
            ax.axvspan(start, end, color="#9e9e9e", alpha=0.2)
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right", ncol=3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(
        f"{result.scenario.name} / {result.driver_name}: object position "
        "(truth, vision measurement, estimate; grey: dropouts)"
    )
    fig.tight_layout()
    return fig


def distance_figure(result: RunResult, stop_distance_m: float | None = None) -> Figure:
    """Smallest distance from the arm's capsules to the person's body and to the offering hand."""
    log = result.log
    t = log["t_s"]
    fig, ax = plt.subplots(figsize=(11, 4))
    ax.plot(t, log["min_human_distance_m"], lw=1.4, label="to the body (all but the offering arm)")
    ax.plot(t, log["min_hand_distance_m"], lw=1.0, alpha=0.8, label="to the offering hand and forearm")
    ax.axhline(0.0, color="k", lw=0.8, label="contact")
    if stop_distance_m is not None:
        ax.axhline(stop_distance_m, color="#e53935", ls="--", lw=0.8, label="stop distance")
    for start, end in result.scenario.human.intrusions:
        ax.axvspan(start, end, color="#e53935", alpha=0.1)
    ax.set_ylabel("distance [m]")
    ax.set_xlabel("time [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{result.scenario.name} / {result.driver_name}: distance from the arm to the person")
    fig.tight_layout()
    return fig
