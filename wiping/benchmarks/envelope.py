"""Benchmark of the envelope engine: the wall time of a fixed small envelope on 1 and 2 workers.

The envelope is :data:`CONDITIONS` conditions of ``tilted_compare`` (tilt 1°–8°) with the Diff law,
:data:`PERIODS` periods each: equal jobs of about 1.5 s, an even number, so that two workers can
share them evenly. Two :class:`~wiping.envelope.engine.Engine` (local Dask clusters of 1 and
2 workers) are started, every worker imports the package and builds a cell once (untimed), and
then the envelope runs into an empty cache on each in turn (timed from the first submission to the
last result), twice; the best time of each counts.

``envelope_wall_1w_s``, ``envelope_wall_2w_s``: those wall times; ``envelope_speedup_2w``: their
ratio (2 at best; the engine's own cost is the distance to 2 when the two cores are free — on a
machine shared with other work it also shows their load).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path

from wiping.config.load import load_scenario
from wiping.envelope.engine import Cache, Engine, Job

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
    from wiping.config.scenario import Scenario
    from wiping.runner import assemble

    assemble(Scenario(), "diff")
    return True


def _wall(engine: Engine, jobs: list[Job]) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        engine.run(jobs, Cache(Path(tmp)), quiet=True)
        return time.perf_counter() - t0


def run(repeats: int = 2) -> dict[str, float]:
    """Figures of the module docstring: the best of ``repeats`` runs for each worker count, the
    two alternating so that both see the same machine load."""
    jobs = _jobs()
    walls: dict[int, list[float]] = {1: [], 2: []}
    with Engine(workers=1) as one, Engine(workers=2) as two:
        for eng, n in ((one, 1), (two, 2)):
            eng.client.wait_for_workers(n)
            eng.client.run(_warm)
        for _ in range(repeats):
            for eng, n in ((one, 1), (two, 2)):
                walls[n].append(_wall(eng, jobs))
    best = {n: min(w) for n, w in walls.items()}
    return {
        "envelope_wall_1w_s": best[1],
        "envelope_wall_2w_s": best[2],
        "envelope_speedup_2w": best[1] / best[2],
    }
