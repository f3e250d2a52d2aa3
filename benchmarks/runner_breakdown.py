"""Where a whole run's task tick spends its wall time, stage by stage.

The runner benchmark (``wiping bench --only runner``) gives one figure for the whole run; this
script splits a run's ticks into the stages of :mod:`wiping.runner.loop`'s data flow. It times
the stages' own methods with ``time.perf_counter`` around each call (wrapped on their classes
for the one timed run: the code and its numbers are the package's, only the timer is added; each
wrap adds about 0.2 µs to a call) and prints, per stage, the wall time per recorded task tick,
µs (the simulation's 4 ms)::

    python benchmarks/runner_breakdown.py steep_tilt
    python benchmarks/runner_breakdown.py tilted_compare --method diff --periods 6 \\
        --set control.physics_hz=500

The stages nest: ``tick`` holds the others but the cell's; ``act`` holds the DMP's step and the
cell's ``step_task`` (the IK, the setpoint and the compiled physics loop of the tick's physics
steps); ``sense`` the sensors and the normal estimate. ``step_task`` is also called by the
settle stage, outside recorded ticks: its figures are per call, the others per recorded tick.
The run is the scenario's ``--method`` (default: its first), after one untimed warm-up run.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

from wiping.app.experiment import run_method
from wiping.cell.cell import WipingCell
from wiping.config.load import load_scenario
from wiping.config.scenario import scenario_runs
from wiping.control.ik import TaskIK
from wiping.dmp.primitive import PeriodicDMP
from wiping.runner.loop import ClosedLoop
from wiping.util.resources import data_file

STAGES: tuple[tuple[type, str, str], ...] = (
    (ClosedLoop, "tick", "tick"),
    (ClosedLoop, "govern", "govern"),
    (ClosedLoop, "_sense", "sense"),
    (ClosedLoop, "_learn_from_laws", "laws + DMP update"),
    (PeriodicDMP, "update", "DMP update"),
    (ClosedLoop, "_act", "act"),
    (PeriodicDMP, "step", "DMP step"),
    (WipingCell, "set_target", "set_target"),
    (WipingCell, "step_task", "step_task"),
    (TaskIK, "step", "IK step"),
    (ClosedLoop, "_record", "record"),
)
"""(class, method, label) of every timed stage."""

PER_CALL = ("step_task", "IK step", "set_target")
"""Stages that also run outside recorded ticks (the settle stage): reported per call."""


def _wrap(
    cls: type, name: str, label: str, wall: dict[str, float], calls: Counter[str]
) -> Callable[..., Any]:
    """Time ``cls.name`` into ``wall[label]``, ``calls[label]``; returns the original."""
    original: Callable[..., Any] = getattr(cls, name)

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            wall[label] += time.perf_counter() - t0
            calls[label] += 1

    setattr(cls, name, timed)
    return original


def breakdown(
    scenario: str, method: str | None = None, periods: int = 6, sets: tuple[str, ...] = ()
) -> dict[str, Any]:
    """The stages' wall time of one run of ``scenario`` (a bundled name), µs per recorded tick
    (per call for :data:`PER_CALL`), with the run's wall time per tick and per physics step."""
    sc = load_scenario(
        data_file("scenarios", f"{scenario}.toml"), [f"task.periods={periods}", *sets]
    )
    runs = [r for r in scenario_runs(sc) if method in (None, r[1])]
    if not runs:
        methods = ", ".join(dict.fromkeys(r[1] for r in scenario_runs(sc)))
        raise SystemExit(f"--method must be one of {scenario}'s: {methods}; got {method!r}")
    run_name, method, sc = runs[0]
    run_method(sc, method)  # warm-up, untimed
    wall: dict[str, float] = dict.fromkeys((label for _, _, label in STAGES), 0.0)
    calls: Counter[str] = Counter()
    originals = [(cls, attr, _wrap(cls, attr, label, wall, calls)) for cls, attr, label in STAGES]
    try:
        t0 = time.perf_counter()
        result = run_method(sc, method)
        total = time.perf_counter() - t0
    finally:
        for cls, attr, original in originals:
            setattr(cls, attr, original)
    ticks = calls["tick"]
    substeps = round(sc.control.physics_hz / sc.control.task_hz)
    stages = {
        label: round(wall[label] / (calls[label] if label in PER_CALL else ticks) * 1e6, 1)
        for _, _, label in STAGES
    }
    return {
        "scenario": scenario,
        "run": run_name,
        "sets": list(sets),
        "recorded_ticks": ticks,
        "status": result.status,
        "run_us_per_tick": round(total / ticks * 1e6, 1),
        "tick_us": stages["tick"],
        "tick_us_per_physics_step": round(stages["tick"] / substeps, 2),
        "stages_us": stages,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="a bundled scenario's name")
    ap.add_argument("--method", default=None)
    ap.add_argument("--periods", type=int, default=6)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args()
    print(json.dumps(breakdown(a.scenario, a.method, a.periods, tuple(a.set)), indent=2))


if __name__ == "__main__":
    main()
