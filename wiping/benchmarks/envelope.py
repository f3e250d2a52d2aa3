"""Benchmark of the envelope engine: the wall time of a fixed small envelope on 1 and 2 workers.

The envelope is :data:`CONDITIONS` conditions of ``tilted_compare`` (tilt 1°–8°) with the Diff law,
:data:`PERIODS` periods each: equal jobs of about 1.5 s, an even number, so that two workers can
share them evenly. For 1 and for 2 workers a :class:`~wiping.envelope.engine.Engine` (a local
Dask cluster) is started, every worker imports the package and builds a cell once (untimed), and
then the envelope runs into an empty cache (timed from the first submission to the last result).

``envelope_wall_1w_s``, ``envelope_wall_2w_s``: those wall times; ``envelope_speedup_2w``: their
ratio (2 at best; the engine's own cost is the distance to 2 when the two cores are free — on a
machine shared with other work it also shows their load).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path

from wiping.envelope.engine import Cache, Engine, Job
from wiping.experiment import load_scenario

CONDITIONS = 8
PERIODS = 5


def _jobs() -> list[Job]:
    base = load_scenario("tilted_compare", [f"task.periods={PERIODS}", "methods=['diff']"])
    jobs = []
    for i in range(CONDITIONS):
        tilt = 1.0 + i
        sc = replace(base, surface=replace(base.surface, tilt_deg=tilt))
        jobs.append(Job(sc, "diff", group=f"tilt={tilt:g}"))
    return jobs


def _warm() -> bool:
    """Import the runner and build one cell in this worker (so that the timed runs do not)."""
    from wiping.runner import assemble
    from wiping.scenario import Scenario

    assemble(Scenario(), "diff")
    return True


def _wall(workers: int, jobs: list[Job]) -> float:
    with Engine(workers=workers) as eng, tempfile.TemporaryDirectory() as tmp:
        eng.client.wait_for_workers(workers)
        eng.client.run(_warm)
        t0 = time.perf_counter()
        eng.run(jobs, Cache(Path(tmp)), quiet=True)
        return time.perf_counter() - t0


def run() -> dict[str, float]:
    """Figures of the module docstring."""
    jobs = _jobs()
    one = _wall(1, jobs)
    two = _wall(2, jobs)
    return {
        "envelope_wall_1w_s": one,
        "envelope_wall_2w_s": two,
        "envelope_speedup_2w": one / two,
    }
