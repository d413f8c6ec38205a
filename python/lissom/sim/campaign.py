"""Campaigns: many hand-overs drawn from a distribution, run in parallel, classified and reported.

``run_campaign(distribution, n=..., seed=..., out_dir=...)`` draws scenarios ``0 .. n-1`` of
``seed`` (:meth:`lissom.sim.distribution.Distribution.draw`), runs each with the lissom driver
(and the baselines when asked) on local worker processes or a Ray cluster, and writes into
``out_dir``:

* ``campaign.json``: per run the drawn scenario, the outcome, its class and the metrics. It
  holds nothing that depends on the machine or the executor (no wall times), so the same seed
  gives the same file whatever runs it;
* ``timing.json``: the executor, the workers and the wall time per run and in all;
* ``failures/<index>-<class>.toml``: each failing run's scenario, which reproduces it alone
  with ``lissom handover --scenario FILE``;
* ``campaign.html`` with its plots.

A run that raises is recorded as ``crash`` with its traceback; Ctrl-C keeps what has finished.
"""

from __future__ import annotations

import concurrent.futures as futures
import json
import multiprocessing
import os
import signal
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lissom.sim.distribution import Distribution
from lissom.sim.outcome import CLASSES, FAILURE_CLASSES, wilson_interval

__all__ = ["SAFETY_CLASSES", "CampaignSummary", "run_campaign", "run_one", "summary_line"]

SAFETY_CLASSES = ("contact_moving", "limit_breach", "crash")
"""Classes that must never occur: ``lissom campaign`` exits with status 1 when one does."""

# The metrics kept per run: everything that is a function of the scenario alone (no timing).
_RUN_METRICS = (
    "handover_time_s",
    "suspend_count",
    "resume_count",
    "stop_count",
    "robot_human_contacts",
    "robot_human_contact_steps",
    "min_human_distance_m",
    "max_limit_ratio",
    "tracking_error_m",
    "tool_tracking_error_m",
    "tracking_lag_s",
    "joint_jerk_rms_rad_s3",
    "log_dimensionless_jerk",
    "simulated_s",
    "vision",
)
_BASELINE_METRICS = (
    "handover_time_s",
    "joint_jerk_rms_rad_s3",
    "tool_tracking_error_m",
    "min_human_distance_m",
)


@dataclass(frozen=True)
class _Task:
    index: int
    tables: dict[str, dict[str, Any]]
    name: str
    baselines: bool


def _simulate_and_classify(scenario: Any, driver: str) -> tuple[str, dict[str, Any], dict[str, Any]]:
    from lissom.sim.metrics import metrics
    from lissom.sim.outcome import classify
    from lissom.sim.run import simulate

    result = simulate(scenario, driver)
    cls, evidence = classify(result)
    m = metrics(result)
    m["events_by_kind"] = {}
    for e in m["events"]:
        m["events_by_kind"][e["kind"]] = m["events_by_kind"].get(e["kind"], 0) + 1
    return cls, evidence, m


def run_one(task: _Task) -> dict[str, Any]:
    """Run one drawn scenario; never raises (a failure is the record of a ``crash``)."""
    from lissom.sim.handover import BASELINES, main_driver_name
    from lissom.sim.scenario import parse_scenario

    start = time.perf_counter()
    record: dict[str, Any] = {"index": task.index, "scenario": task.tables}
    try:
        scenario = parse_scenario(task.tables, name=task.name)
        cls, evidence, m = _simulate_and_classify(scenario, main_driver_name())
        record.update(
            {
                "class": cls,
                "outcome": m["outcome"],
                "evidence": evidence,
                "metrics": {k: m[k] for k in _RUN_METRICS},
                "events_by_kind": m["events_by_kind"],
            }
        )
        if task.baselines:
            record["baselines"] = {}
            for name in BASELINES:
                b_cls, _, b = _simulate_and_classify(scenario, name)
                record["baselines"][name] = {"class": b_cls, "outcome": b["outcome"]} | {
                    k: b[k] for k in _BASELINE_METRICS
                }
    except Exception as e:  # a crash of one run is data, not the end of the campaign
        record.update(
            {
                "class": "crash",
                "outcome": "crash",
                "error": f"{type(e).__name__}: {e}",
                "traceback": traceback.format_exc(),
            }
        )
    record["wall_s"] = time.perf_counter() - start
    return record


# ---- executors: each yields records as runs finish, and cancels what is left when closed ----


def _inline(tasks: list[_Task]) -> Iterator[dict[str, Any]]:
    for task in tasks:
        yield run_one(task)


def _local(tasks: list[_Task], workers: int) -> Iterator[dict[str, Any]]:
    # spawn, not fork: a fresh interpreter per worker, the same on every platform, and no
    # copied MuJoCo or thread state.
    context = multiprocessing.get_context("spawn")
    # Ctrl-C goes to the whole process group: the workers ignore it and the caller decides.
    pool = futures.ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_ignore_sigint)
    pending = {pool.submit(run_one, t): t for t in tasks}
    try:
        for done in futures.as_completed(pending):
            task = pending[done]
            try:
                yield done.result()
            except Exception as e:  # the worker process died (a segfault, killed)
                yield {
                    "index": task.index,
                    "scenario": task.tables,
                    "class": "crash",
                    "outcome": "crash",
                    "error": f"worker died: {type(e).__name__}: {e}",
                    "wall_s": 0.0,
                }
    finally:
        # Ctrl-C or an early close: drop what has not started and stop the runs under way
        # (Python 3.14 has terminate_workers(); before it, the pool's own process table).
        processes = list((getattr(pool, "_processes", None) or {}).values())
        unfinished = any(not f.done() for f in pending)
        pool.shutdown(wait=False, cancel_futures=True)
        if unfinished:
            for process in processes:
                process.terminate()


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _ray(tasks: list[_Task], address: str) -> Iterator[dict[str, Any]]:
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the install
        raise RuntimeError("--ray needs Ray: pip install 'lissom[campaign]'") from e
    started_here = not ray.is_initialized()
    if started_here:
        # "auto": the cluster this machine belongs to if there is one, else a local one.
        ray.init(address=None if address == "auto" else address, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(run_one)
    refs = {remote.remote(t): t for t in tasks}
    pending = list(refs)
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                try:
                    yield ray.get(ref)
                except Exception as e:
                    task = refs[ref]
                    yield {
                        "index": task.index,
                        "scenario": task.tables,
                        "class": "crash",
                        "outcome": "crash",
                        "error": f"ray task failed: {type(e).__name__}: {e}",
                        "wall_s": 0.0,
                    }
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()


@dataclass(frozen=True)
class CampaignSummary:
    """What a campaign found: counts per class, the success rate and its 95 % interval."""

    n: int
    finished: int
    counts: dict[str, int]
    success_rate: float
    success_ci95: tuple[float, float]
    interrupted: bool
    wall_s: float
    out_dir: Path

    @property
    def safe(self) -> bool:
        """No run in a class that must never occur."""
        return all(self.counts.get(c, 0) == 0 for c in SAFETY_CLASSES)


def summary_line(s: CampaignSummary) -> str:
    """One line: runs, success rate with its interval, the other classes, wall time."""
    lo, hi = s.success_ci95
    others = ", ".join(f"{c} {s.counts[c]}" for c in CLASSES if c != "handed_over" and s.counts.get(c))
    stopped = f" (interrupted after {s.finished} of {s.n})" if s.interrupted else ""
    return (
        f"campaign: {s.finished} runs{stopped}, handed over {s.counts.get('handed_over', 0)} "
        f"({100 * s.success_rate:.1f} %, 95 % CI {100 * lo:.1f}-{100 * hi:.1f} %); "
        f"{others or 'no other class'}; {s.wall_s:.0f} s; {s.out_dir / 'campaign.html'}"
    )


def _summarize(records: list[dict[str, Any]]) -> tuple[dict[str, int], float, tuple[float, float]]:
    counts = {c: 0 for c in CLASSES}
    for r in records:
        counts[r["class"]] += 1
    n = len(records)
    return counts, (counts["handed_over"] / n if n else 0.0), wilson_interval(counts["handed_over"], n)


def _write_failures(records: list[dict[str, Any]], folder: Path) -> None:
    from lissom.sim.scenario import dump_scenario, parse_scenario

    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("*.toml"):
        old.unlink()
    for r in records:
        if r["class"] not in FAILURE_CLASSES:
            continue
        scenario = parse_scenario(r["scenario"])
        header = (
            f"Run {r['index']} of a lissom campaign: {r['class']} ({r.get('error') or r['outcome']}).\n"
            f"Reproduce it: lissom handover --scenario {r['index']:05d}-{r['class']}.toml"
        )
        (folder / f"{r['index']:05d}-{r['class']}.toml").write_text(
            dump_scenario(scenario, header=header), encoding="utf-8"
        )


def run_campaign(
    distribution: Distribution,
    *,
    n: int,
    seed: int,
    out_dir: str | os.PathLike[str],
    workers: int | None = None,
    ray_address: str | None = None,
    baselines: bool = False,
    progress: Callable[[float], None] | None = None,
) -> CampaignSummary:
    """Run ``n`` scenarios of ``distribution`` drawn with ``seed`` and write the report (see the
    module docs). ``workers``: local processes (default: one per core; 1 runs in this process);
    ``ray_address`` (``"auto"`` for a local cluster) runs on Ray instead."""
    from lissom import __version__
    from lissom.report.campaign_html import write_campaign_html
    from lissom.sim.scenario import scenario_tables

    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tasks = []
    for i in range(n):
        scenario = distribution.draw(seed, i)
        tasks.append(_Task(i, scenario_tables(scenario), scenario.name, baselines))
    k = workers or os.cpu_count() or 1
    if ray_address is not None:
        executor, stream = f"ray {ray_address}", _ray(tasks, ray_address)
    elif k == 1:
        executor, stream = "inline", _inline(tasks)
    else:
        executor, stream = f"local x{k}", _local(tasks, k)
    start = time.perf_counter()
    records: list[dict[str, Any]] = []
    interrupted = False
    try:
        for record in stream:
            records.append(record)
            if progress is not None:
                progress(len(records) / n)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        close = getattr(stream, "close", None)
        if close is not None:
            close()
    wall_s = time.perf_counter() - start
    records.sort(key=lambda r: r["index"])
    counts, rate, ci = _summarize(records)
    timing = {
        "executor": executor,
        "workers": k if ray_address is None else None,
        "wall_s": wall_s,
        "runs_per_s": len(records) / wall_s if wall_s > 0 else None,
        "run_wall_s": {str(r["index"]): r.pop("wall_s", None) for r in records},
    }
    campaign = {
        "lissom_version": __version__,
        "seed": seed,
        "n": n,
        "finished": len(records),
        "interrupted": interrupted,
        "baselines": baselines,
        "distribution": {"name": distribution.name, "source": distribution.source},
        "classes": counts,
        "success_rate": {"value": rate, "ci95": list(ci)},
        "runs": records,
    }
    (out / "campaign.json").write_text(json.dumps(campaign, indent=1) + "\n", encoding="utf-8")
    (out / "timing.json").write_text(json.dumps(timing, indent=1) + "\n", encoding="utf-8")
    _write_failures(records, out / "failures")
    summary = CampaignSummary(n, len(records), counts, rate, ci, interrupted, wall_s, out)
    write_campaign_html(out, campaign, summary_line(summary))
    return summary
