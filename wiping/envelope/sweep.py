"""The robust fair-gain sweep: for each law, the largest gain without error growth on every one of
a set of hard conditions.

The conditions are the ``[sweep] hard`` list of an envelope file (``envelopes/default.toml``:
conditions of the ``tilted_compare`` envelope where the laws are closest to instability). In every
one of them every law runs ``periods`` (default 60) periods for each gain of a geometric grid
(steps of √2, in the laws' per-period units, ``docs/method.md``). A gain *passes* when

1. the run does not diverge;
2. its error does not grow within the run: the mean force RMS of the last 5 periods is at
   most ``1.5 ×`` the smallest 5-period mean from period 10 on, plus 0.05 N;
3. raising the gain to it did not make the end result worse: its final 5-period mean is
   at most ``1.5 ×`` that of the next smaller grid gain, plus 0.05 N (an instability that
   sets in at once, such as a limit cycle from the first period, shows only this way).

A law's *critical gain* in one condition is the largest grid gain that passes together with every
smaller one; its critical gain is the smallest over the conditions, and the fair default is half of
that. The runs go through the envelope's engine (:mod:`wiping.envelope.engine`: Dask, cached under
the output folder, resumable). ``wiping sweep`` writes ``sweep.json`` and ``sweep.png`` (force RMS
at period 20 and the last period against gain, per law and condition).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wiping.config.scenario import Scenario
from wiping.util.validation import check_int

if TYPE_CHECKING:
    from wiping.envelope import Envelope
    from wiping.envelope.engine import Engine

GAIN_FIELDS = {"velocity_resolved": "kp", "direct": "kl", "diff": "kl"}
GRIDS: dict[str, list[float]] = {
    "velocity_resolved": [0.0025 * 2 ** (k / 2) for k in range(10)],  # kp, m/(N·s)
    "direct": [2e-5 * 2 ** (k / 2) for k in range(13)],  # kl, m/(N·period)
    "diff": [2.5e-4 * 2 ** (k / 2) for k in range(21)],  # kl, m/(N·period)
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


def check_sweep(periods: int, workers: int | None, prefix: str = "") -> None:
    """Raise :class:`~wiping.errors.ConfigError` unless ``periods`` and ``workers`` can make a
    sweep (``prefix`` ``"--"`` names them as the command's options; ``workers`` None: the
    engine's default)."""
    check_int(f"{prefix}periods", periods, MIN_PERIODS, 10000)
    if workers is not None:
        check_int(f"{prefix}workers", workers, 1, MAX_WORKERS)


def hard_conditions(env: Envelope) -> dict[str, Scenario]:
    """The envelope's ``[sweep] hard`` conditions, name → scenario."""
    from wiping.errors import ConfigError

    if not env.hard:
        raise ConfigError(f"{env.path}: [sweep] hard lists no conditions")
    return {name: env.condition(name).scenario for name in env.hard}


def _law_summary(method: str, by_condition: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    per: dict[str, Any] = {}
    for cond, runs in by_condition.items():
        per[cond] = {"runs": runs, "critical_gain": critical_gain(runs)}
    criticals = [v["critical_gain"] for v in per.values()]
    critical = None if any(c is None for c in criticals) else min(criticals)
    limiting = [c for c, v in per.items() if v["critical_gain"] == critical] if critical else []
    return {
        "gain_name": GAIN_FIELDS[method],
        "conditions": per,
        "critical_gain": critical,
        "limiting_conditions": limiting,
        "fair_gain": None if critical is None else critical / 2,
    }


def sweep(
    conditions: Mapping[str, Scenario] | Scenario,
    periods: int = 60,
    methods: Sequence[str] = tuple(GRIDS),
    *,
    cache_dir: Path = Path("out/sweep"),
    scheduler: str | None = None,
    workers: int | None = None,
    quiet: bool = True,
    engine: Engine | None = None,
) -> dict[str, Any]:
    """Run every grid gain of every law in every condition; returns per law and condition the
    runs and critical gains, the law's critical gain (the smallest), the conditions that set it,
    and the fair default (half of it).

    ``conditions`` is name → scenario (or one scenario, named ``nominal``); the runs go to
    ``engine`` (or a new :class:`~wiping.envelope.engine.Engine` from ``scheduler``/``workers``)
    and are cached under ``cache_dir``.
    """
    from wiping.envelope.engine import Cache, Engine, Job

    check_sweep(periods, workers)

    if isinstance(conditions, Scenario):
        conditions = {"nominal": conditions}
    keys = [(c, m, g) for m in methods for c in conditions for g in GRIDS[m]]
    jobs = [Job(with_gain(conditions[c], m, g, periods), m, group=f"{m}/{c}") for c, m, g in keys]
    cache = Cache(cache_dir)
    if engine is None:
        with Engine(scheduler, workers) as eng:
            done = eng.run(jobs, cache, label="sweep", quiet=quiet)
    else:
        done = engine.run(jobs, cache, label="sweep", quiet=quiet)
    out: dict[str, Any] = {"periods": periods, "conditions": list(conditions), "laws": {}}
    for m in methods:
        by_condition: dict[str, list[dict[str, Any]]] = {}
        for (c, mm, g), job in zip(keys, jobs, strict=True):
            if mm != m:
                continue
            r = done[job.digest]
            rms = list(r.get("rms") or [])
            by_condition.setdefault(c, []).append(
                {
                    "gain": g,
                    "status": r["status"],
                    "reason": r.get("reason"),
                    "rms": rms,
                    "grows": grows(rms, r["status"], periods),
                }
            )
        out["laws"][m] = _law_summary(m, by_condition)
    return out


def plot(result: dict[str, Any], path: Path) -> Path:
    """Force RMS at period 20 (dashed) and the last period (solid) against gain, one panel per
    law, one colour per condition; the critical gain of each condition (tick), the fair gain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    from wiping.analysis.figures import save

    laws = result["laws"]
    k_last = result["periods"]
    fig, axes = plt.subplots(1, len(laws), figsize=(4.4 * len(laws), 3.8), constrained_layout=True)
    for ax, (m, info) in zip(np.atleast_1d(axes), laws.items(), strict=True):
        for i, (cond, per) in enumerate(info["conditions"].items()):
            runs = per["runs"]
            gains = [r["gain"] for r in runs]
            colour = f"C{i}"
            for k, ls in ((20, "--"), (k_last, "-")):
                vals = [r["rms"][k - 1] if len(r["rms"]) >= k else math.nan for r in runs]
                ax.loglog(
                    gains,
                    vals,
                    ls,
                    color=colour,
                    lw=1,
                    marker="o",
                    ms=2,
                    label=cond if k == k_last else None,
                )
            bad = [r["gain"] for r in runs if r["status"] != "ok"]
            if bad:
                ax.plot(bad, [ax.get_ylim()[1]] * len(bad), "x", color=colour)
            if per["critical_gain"]:
                ax.axvline(per["critical_gain"], color=colour, lw=0.8, alpha=0.5)
        ax.xaxis.set_minor_formatter(NullFormatter())
        if info["fair_gain"]:
            ax.axvline(info["fair_gain"], color="k", ls="--", lw=1.2, label="fair gain")
        ax.set_title(f"{m}: critical {info['critical_gain'] or 0:.3g}")
        ax.set_xlabel(info["gain_name"])
        ax.set_ylabel(f"force RMS (N), period {k_last} (solid), 20 (dashed)")
        ax.legend(fontsize=6)
    return save(fig, path)
