"""Benchmark of a whole run: runner + DMP + law + cell, as ``wiping run`` executes it.

``runner_realtime_factor`` is simulated time over wall time for the adaptation stage of
``tilted_compare`` with the Diff law (5 periods = 10 s simulated, after the settle stage
and warm-up, which are excluded by timing two run lengths and taking the difference);
``runner_step_us`` is the wall time per 1 ms physics step of that loop, everything included.
"""

from __future__ import annotations

import time
from pathlib import Path

from wiping.experiment import load_scenario
from wiping.runner import run_method

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "tilted_compare.toml"


def _wall(periods: int) -> float:
    sc = load_scenario(SCENARIO, [f"task.periods={periods}"])
    t0 = time.perf_counter()
    run_method(sc, "diff")
    return time.perf_counter() - t0


def run() -> dict[str, float]:
    """Figures of the module docstring (best of two)."""
    short = min(_wall(1) for _ in range(2))
    long = min(_wall(6) for _ in range(2))
    sim_s = 5 * 2.0
    per_step = (long - short) / (sim_s * 1000.0)
    return {
        "runner_step_us": per_step * 1e6,
        "runner_realtime_factor": 1e-3 / per_step,
    }
