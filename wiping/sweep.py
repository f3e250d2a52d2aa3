"""The fair-gain sweep: for each law, the largest gain without error growth on the tilted table.

Every law runs ``periods`` (default 60) periods of the ``tilted_compare`` scenario for each
gain of a geometric grid (steps of √2). A gain *passes* when

1. the run does not diverge;
2. its error does not grow within the run: the mean force RMS of the last 5 periods is at
   most ``1.5 ×`` the smallest 5-period mean from period 10 on, plus 0.05 N;
3. raising the gain to it did not make the end result worse: its final 5-period mean is
   at most ``1.5 ×`` that of the next smaller grid gain, plus 0.05 N (an instability that
   sets in at once, such as a limit cycle from the first period, shows only this way).

The *critical gain* is the largest grid gain that passes together with every smaller one;
the fair default is half of it. ``wiping sweep`` writes ``sweep.json`` and ``sweep.png``
(force RMS at periods 10, 20 and the last against gain, per law).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from wiping._validation import check_int
from wiping.scenario import Scenario

GAIN_FIELDS = {"velocity_resolved": "kp", "direct": "kl", "diff": "kl"}
GRIDS: dict[str, list[float]] = {
    "velocity_resolved": [0.0025 * 2 ** (k / 2) for k in range(10)],
    "direct": [0.0005 * 2 ** (k / 2) for k in range(10)],
    "diff": [0.0001 * 2 ** (k / 2) for k in range(26)],
}


def with_gain(scenario: Scenario, method: str, gain: float, periods: int) -> Scenario:
    """``scenario`` with ``method``'s gain replaced and ``periods`` periods."""
    gains = scenario.gains
    law = dataclasses.replace(getattr(gains, method), **{GAIN_FIELDS[method]: gain})
    return dataclasses.replace(
        scenario,
        methods=[method],
        gains=dataclasses.replace(gains, **{method: law}),
        task=dataclasses.replace(scenario.task, periods=periods),
    )


REL_TOL = 1.5
ABS_TOL_N = 0.05


def _late(rms: Sequence[float] | np.ndarray) -> float:
    return float(np.mean(rms[-5:]))


def grows(rms: Sequence[float], status: str, periods: int) -> bool:
    """Criteria 1 and 2 of the module docstring."""
    if status != "ok" or len(rms) < periods:
        return True
    a = np.asarray(rms, dtype=float)
    running = np.convolve(a[9:], np.ones(5) / 5, mode="valid")
    return _late(a) > REL_TOL * float(running.min()) + ABS_TOL_N


def critical_gain(runs: Sequence[dict[str, Any]]) -> float | None:
    """The largest gain passing criteria 1–3 with every smaller one (``runs`` sorted by gain)."""
    critical = None
    previous: float | None = None
    for r in runs:
        if r["grows"]:
            break
        late = _late(r["rms"])
        if previous is not None and late > REL_TOL * previous + ABS_TOL_N:
            break
        critical, previous = r["gain"], late
    return critical


MIN_PERIODS = 14
"""The criteria compare 5-period means from period 10 on: at least 14 periods."""
MAX_WORKERS = 64


def check_sweep(periods: int, workers: int, prefix: str = "") -> None:
    """Raise :class:`~wiping.errors.ConfigError` unless ``periods`` and ``workers`` can make a
    sweep (``prefix`` ``"--"`` names them as the command's options)."""
    check_int(f"{prefix}periods", periods, MIN_PERIODS, 10000)
    check_int(f"{prefix}workers", workers, 1, MAX_WORKERS)


def _one(args: tuple[Scenario, str, float, int]) -> dict[str, Any]:
    from wiping.runner import run_method

    scenario, method, gain, periods = args
    r = run_method(with_gain(scenario, method, gain, periods), method)
    rms = r.metrics["force_rms_per_period"]
    return {
        "method": method,
        "gain": gain,
        "status": r.status,
        "reason": r.reason,
        "rms": rms,
        "grows": grows(rms, r.status, periods),
    }


def sweep(
    scenario: Scenario,
    periods: int = 60,
    methods: Sequence[str] = tuple(GRIDS),
    workers: int = 2,
) -> dict[str, Any]:
    """Run the grid; returns per-law results, critical gains and fair defaults.

    ``periods`` is in [14, 10000] (the growth criterion needs 5-period means from period 10 on),
    ``workers`` in [1, 64]; both are checked before any job starts.
    """
    check_sweep(periods, workers)
    jobs = [(scenario, m, g, periods) for m in methods for g in GRIDS[m]]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(pool.map(_one, jobs))
    out: dict[str, Any] = {"periods": periods, "laws": {}}
    for m in methods:
        mine = sorted((r for r in rows if r["method"] == m), key=lambda r: r["gain"])
        critical = critical_gain(mine)
        out["laws"][m] = {
            "gain_name": GAIN_FIELDS[m],
            "runs": mine,
            "critical_gain": critical,
            "fair_gain": None if critical is None else critical / 2,
        }
    return out


def plot(result: dict[str, Any], path: Path) -> Path:
    """Force RMS at periods 10, 20 and the last against gain, one panel per law."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    from wiping.figures import save

    laws = result["laws"]
    fig, axes = plt.subplots(1, len(laws), figsize=(4.2 * len(laws), 3.6), constrained_layout=True)
    for ax, (m, info) in zip(np.atleast_1d(axes), laws.items(), strict=True):
        gains = [r["gain"] for r in info["runs"]]
        for k in (10, 20, result["periods"]):
            vals = [r["rms"][k - 1] if len(r["rms"]) >= k else math.nan for r in info["runs"]]
            ax.loglog(gains, vals, "o-", ms=3, label=f"period {k}")
        diverged = [r["gain"] for r in info["runs"] if r["status"] != "ok"]
        if diverged:
            ax.plot(diverged, [ax.get_ylim()[1]] * len(diverged), "rx", label="diverged")
        ax.xaxis.set_minor_formatter(NullFormatter())
        if info["critical_gain"]:
            ax.axvspan(info["critical_gain"] * 1.01, gains[-1] * 1.2, color="red", alpha=0.07, lw=0)
        if info["fair_gain"]:
            ax.axvline(info["fair_gain"], color="k", ls="--", lw=1, label="fair gain")
        ax.set_title(m)
        ax.set_xlabel(info["gain_name"])
        ax.set_ylabel("force RMS (N)")
        ax.legend(fontsize=7)
    return save(fig, path)
