"""Benchmark of a whole run: runner + DMP + law + cell, as ``wiping run`` executes it.

``runner_realtime_factor`` is simulated time over wall time for the adaptation stage of
``tilted_compare`` with the Diff law (5 periods = 10 s simulated, after the settle stage
and warm-up, which are excluded by timing two run lengths and taking the difference);
``runner_step_us`` is the wall time per 1 ms physics step of that loop, everything included.

With ``long=True`` (``wiping bench --only runner --long``, about a minute more) it also runs
``tilted_compare`` as ``wiping run`` does (its three laws, every result kept) for 10 and for 60
periods, each in a fresh process (:func:`length_figures`), and reports:

* ``runner_period_s_10``, ``runner_period_s_60``: wall time per adaptation period (2 s
  simulated), the mean over the three laws' adaptation stages (the first to the last recorded
  tick, so set-up, settle and warm-up are left out), s;
* ``runner_period_growth``: their ratio, 60 over 10 (1 when the cost of a period does not grow
  with the length of the run);
* ``runner_period_cpu_s_10``, ``runner_period_cpu_s_60``, ``runner_period_cpu_growth``: the same
  from the process's CPU time (``time.process_time``), which other work on a shared machine moves
  less than the wall time;
* ``runner_peak_rss_mb_60``: the peak resident memory of the 60-period process
  (``getrusage``'s ``ru_maxrss``, MiB), imports and all three results included;
* ``runner_series_mb_60``: the bytes of the three runs' series arrays held in memory, MiB, and
  ``runner_npz_mb_60`` the size of their ``.npz`` files as ``wiping run`` writes them, MiB.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from wiping.app.experiment import run_method
from wiping.config.load import load_scenario
from wiping.util.atomic import atomic_save_npz
from wiping.util.resources import data_file

SCENARIO = data_file("scenarios", "tilted_compare.toml")
MIB = 1024.0 * 1024.0


def _wall(periods: int, sets: tuple[str, ...] = ()) -> float:
    sc = load_scenario(SCENARIO, [f"task.periods={periods}", *sets])
    t0 = time.perf_counter()
    run_method(sc, "diff")
    return time.perf_counter() - t0


def run(long: bool = False, sets: tuple[str, ...] = ()) -> dict[str, float]:
    """Figures of the module docstring (best of two); ``long`` adds the run-length figures;
    ``sets`` (``KEY=VALUE``, as ``wiping run --set``) change the scenario of the timed runs
    (``wiping bench --only runner --set control.speed_governor=false``)."""
    short = min(_wall(1, sets) for _ in range(2))
    long_wall = min(_wall(6, sets) for _ in range(2))
    sim_s = 5 * 2.0
    per_step = (long_wall - short) / (sim_s * 1000.0)
    out = {
        "runner_step_us": per_step * 1e6,
        "runner_realtime_factor": 1e-3 / per_step,
    }
    if long:
        out.update(length_figures(sets=sets))
    return out


def length_figures(
    short: int = 10,
    long: int = 60,
    methods: tuple[str, ...] | None = None,
    sets: tuple[str, ...] = (),
) -> dict[str, float]:
    """The run-length figures of the module docstring for runs of ``short`` and ``long``
    periods (``methods``: default the scenario's three; ``sets``: as :func:`run`'s), each in
    its own process."""
    a, b = _child(short, methods, sets), _child(long, methods, sets)
    return {
        f"runner_period_s_{short}": a["period_s"],
        f"runner_period_s_{long}": b["period_s"],
        "runner_period_growth": b["period_s"] / a["period_s"],
        f"runner_period_cpu_s_{short}": a["period_cpu_s"],
        f"runner_period_cpu_s_{long}": b["period_cpu_s"],
        "runner_period_cpu_growth": b["period_cpu_s"] / a["period_cpu_s"],
        f"runner_peak_rss_mb_{long}": b["peak_rss_mb"],
        f"runner_series_mb_{long}": b["series_mb"],
        f"runner_npz_mb_{long}": b["npz_mb"],
    }


def _child(
    periods: int, methods: tuple[str, ...] | None, sets: tuple[str, ...] = ()
) -> dict[str, float]:
    cmd = [sys.executable, "-m", "wiping.benchmarks.runner", "--periods", str(periods)]
    if methods:
        cmd += ["--methods", ",".join(methods)]
    for key in sets:
        cmd += ["--set", key]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    figures: dict[str, float] = json.loads(done.stdout.strip().splitlines()[-1])
    return figures


def measure_length(
    periods: int, methods: tuple[str, ...] | None = None, sets: tuple[str, ...] = ()
) -> dict[str, float]:
    """In this process: ``tilted_compare`` with ``periods`` periods (and the keys ``sets``),
    every law of ``methods`` (default the scenario's), their results kept as ``wiping run`` keeps
    them; the figures of :func:`length_figures` for this one length (``period_s``,
    ``period_cpu_s``, ``peak_rss_mb``, ``series_mb``, ``npz_mb``)."""
    sc = load_scenario(SCENARIO, [f"task.periods={periods}", *sets])
    stamps: list[float] = []
    cpu: list[float] = []

    def on_tick(cell: Any, t: float) -> None:
        stamps.append(time.perf_counter())
        cpu.append(time.process_time())

    results, per_period, per_period_cpu = [], [], []
    for method in methods or sc.methods:
        stamps.clear()
        cpu.clear()
        result = run_method(sc, method, on_tick=on_tick, visual=False)  # on_tick only times
        if result.status != "ok":
            raise RuntimeError(f"{method} {result.status}: {result.reason}")
        ticks = len(stamps)
        per_period.append((stamps[-1] - stamps[0]) / (ticks - 1) * ticks / periods)
        per_period_cpu.append((cpu[-1] - cpu[0]) / (ticks - 1) * ticks / periods)
        results.append(result)
    series = sum(v.nbytes for r in results for v in r.series.values())
    with tempfile.TemporaryDirectory() as tmp:
        npz = 0
        for r in results:
            path = Path(tmp) / f"{r.name}.npz"
            atomic_save_npz(path, **r.series)  # as wiping run writes it
            npz += path.stat().st_size
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    return {
        "period_s": float(np.mean(per_period)),
        "period_cpu_s": float(np.mean(per_period_cpu)),
        "peak_rss_mb": peak_kb / 1024.0,
        "series_mb": series / MIB,
        "npz_mb": npz / MIB,
    }


def main(argv: list[str] | None = None) -> None:
    """``python -m wiping.benchmarks.runner --periods N [--methods a,b] [--set KEY=VALUE ...]``:
    one JSON line of :func:`measure_length` (the child process of :func:`length_figures`)."""
    ap = argparse.ArgumentParser(prog="python -m wiping.benchmarks.runner")
    ap.add_argument("--periods", type=int, required=True)
    ap.add_argument("--methods", default=None)
    ap.add_argument("--set", action="append", default=[], dest="sets")
    args = ap.parse_args(argv)
    methods = tuple(args.methods.split(",")) if args.methods else None
    print(json.dumps(measure_length(args.periods, methods, tuple(args.sets))))


if __name__ == "__main__":
    main()
