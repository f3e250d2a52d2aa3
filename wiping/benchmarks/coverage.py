"""Benchmark of the dirt layer (area wiping, :mod:`wiping.scene.dirt`) against the run it measures.

``coverage_share_of_run`` is the wall time of the dirt update (the replay of the run's recorded
contact over the layer, :func:`wiping.runner.dirt.wipe`) over the whole run's wall time, on
``area_lissajous`` with the Diff law (``periods`` adaptation periods of 10 s, 5 mm cells);
``coverage_update_us_per_tick`` is that time per recorded task tick.
"""

from __future__ import annotations

from wiping.app.experiment import run_method
from wiping.config.load import load_scenario
from wiping.util.resources import data_file

SCENARIO = data_file("scenarios", "area_lissajous.toml")


def run(periods: int = 3) -> dict[str, float]:
    """Figures of the module docstring (one run)."""
    sc = load_scenario(SCENARIO, [f"task.periods={periods}"])
    r = run_method(sc, "diff")
    seconds = float(r.metrics["coverage_seconds"])
    ticks = r.series["t"].size
    return {
        "coverage_share_of_run": seconds / r.wall_seconds,
        "coverage_update_us_per_tick": 1e6 * seconds / max(ticks, 1),
        "coverage_run_wall_s": r.wall_seconds,
    }
