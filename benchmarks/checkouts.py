"""Whole runs of two checkouts of the package, alternating, so that a noisy machine's load falls
on both alike: the speed of a change, before against after.

Each measurement is a fresh process with ``PYTHONPATH`` set to one checkout (its own compiled
loop built or copied in place): it loads a bundled scenario with ``task.periods`` set, runs one
method once untimed (imports, caches), then twice timed, and reports the faster
(:func:`wiping.app.experiment.run_method`, the run and its metrics). The checkouts alternate
for ``--rounds`` rounds; printed as JSON per case: each checkout's best round and median, and
their ratio (before over after: above 1 the second is faster)::

    git worktree add /tmp/before <rev>  # and its extension: python setup.py build_ext --inplace
    python benchmarks/checkouts.py /tmp/before . --rounds 5 \\
        --case steep_tilt:diff:6 --case wavy_surface:diff:3 --case tilted_compare:diff:6
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _child(name: str, method: str, periods: int) -> None:
    """One measurement, in this process (the checkout is the one on ``PYTHONPATH``)."""
    from wiping.app.experiment import run_method
    from wiping.config.load import load_scenario
    from wiping.util.resources import data_file

    sc = load_scenario(data_file("scenarios", f"{name}.toml"), [f"task.periods={periods}"])
    run_method(sc, method)  # untimed
    walls = []
    for _ in range(2):
        t0 = time.perf_counter()
        run_method(sc, method)
        walls.append(time.perf_counter() - t0)
    print(json.dumps(min(walls)))


def _measure(tree: Path, case: str) -> float:
    name, method, periods = case.split(":")
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", name, method, periods]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tree, check=True)
    return float(json.loads(out.stdout.strip().splitlines()[-1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("before", type=Path, nargs="?")
    ap.add_argument("after", type=Path, nargs="?")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--case", action="append", default=[], metavar="SCENARIO:METHOD:PERIODS")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        _child(a.child[0], a.child[1], int(a.child[2]))
        return
    if a.before is None or a.after is None or not a.case:
        ap.error("give the two checkouts and at least one --case")
    for case in a.case:
        if len(case.split(":")) != 3 or not case.split(":")[2].isdigit():
            ap.error(f"--case must be SCENARIO:METHOD:PERIODS, got {case!r}")
    trees = {"before": a.before.resolve(), "after": a.after.resolve()}
    walls: dict[str, dict[str, list[float]]] = {c: {k: [] for k in trees} for c in a.case}
    for _ in range(a.rounds):
        for case in a.case:
            for key, tree in trees.items():
                walls[case][key].append(_measure(tree, case))
    out = {}
    for case, w in walls.items():
        best = {k: min(v) for k, v in w.items()}
        out[case] = {
            "best_s": {k: round(v, 3) for k, v in best.items()},
            "median_s": {k: round(statistics.median(v), 3) for k, v in w.items()},
            "before_over_after_best": round(best["before"] / best["after"], 3),
        }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
