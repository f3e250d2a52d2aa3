"""The envelope's outputs: ``envelope.csv``, ``claims.json`` and two figures, each written
atomically (:mod:`wiping.util.atomic`).

``envelope.csv`` has one row per condition × method, in the design's order: ``condition``,
``kind``, the value of every factor, ``method``, ``status``, ``reason``, ``rms_1``, ``rms_10``,
``rms_20``, ``rms_last`` (force RMS of those periods, N), ``hysteresis`` (N), ``contact_fraction``,
``periods_to_1N`` and ``wall_s`` (the run's wall time on its worker). Numbers have 6 significant
digits; a missing one (a period the run did not reach) is empty.

``claims.json``: for each Fig. 4 claim (:mod:`wiping.envelope.claims`) the number of conditions
where it holds, out of how many it was evaluated in, and every condition where it fails with the
reason; the runs that diverged; every claim's verdict per condition; and each run's cache digest
(:func:`~wiping.envelope.engine.job_digest`: scenario, method, package version).

``rms20_by_factor.png``: RMS at period 20 against each factor's levels, one line per law through the
one-factor conditions (the nominal included), the corners as open markers. ``claims_map.png``: the
pass/fail map, conditions × claims.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from wiping.envelope.claims import CLAIMS, Outcome, Verdict, judge
from wiping.envelope.spec import Condition, Envelope
from wiping.util.atomic import atomic_write_text, dump_json

METRIC_COLUMNS = (
    "status",
    "reason",
    "rms_1",
    "rms_10",
    "rms_20",
    "rms_last",
    "hysteresis",
    "contact_fraction",
    "periods_to_1N",
    "wall_s",
)


def _num(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "" if not np.isfinite(value) else f"{value:.6g}"
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def _at(rms: Sequence[float], k: int) -> float | None:
    return float(rms[k - 1]) if len(rms) >= k else None


def row(env: Envelope, c: Condition, method: str, result: Mapping[str, Any]) -> dict[str, Any]:
    """One row of ``envelope.csv`` (values not yet formatted)."""
    rms = list(result.get("rms") or [])
    out: dict[str, Any] = {"condition": c.name, "kind": c.kind}
    out.update({k: c.values[k] for k in env.factor_keys})
    out.update(
        method=method,
        status=result["status"],
        reason=result.get("reason") or "",
        rms_1=_at(rms, 1),
        rms_10=_at(rms, 10),
        rms_20=_at(rms, 20),
        rms_last=float(rms[-1]) if rms else None,
        hysteresis=result.get("hysteresis"),
        contact_fraction=result.get("contact_fraction"),
        periods_to_1N=result.get("periods_to_1N"),
        wall_s=result.get("wall_s"),
    )
    return out


def csv_text(env: Envelope, rows: Sequence[Mapping[str, Any]]) -> str:
    """``envelope.csv`` as text (``\\n`` line ends)."""
    buf = io.StringIO()
    columns = ["condition", "kind", *env.factor_keys, "method", *METRIC_COLUMNS]
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_num(r[c]) if c not in ("reason",) else r[c] for c in columns])
    return buf.getvalue()


def verdicts(
    env: Envelope, results: Mapping[str, Mapping[str, Mapping[str, Any]]]
) -> dict[str, dict[str, Verdict]]:
    """condition → claim → verdict; ``results`` is condition → method → result."""
    return {c.name: judge(Outcome(results[c.name], env.periods)) for c in env.conditions}


def claims_summary(
    env: Envelope,
    results: Mapping[str, Mapping[str, Mapping[str, Any]]],
    table: Mapping[str, Mapping[str, Verdict]],
    digests: Mapping[str, Mapping[str, str]] | None = None,
) -> dict[str, Any]:
    """The content of ``claims.json`` (module docstring); ``digests`` (condition → method → the
    run's cache digest) is recorded so that a stored result can be matched to the scenarios, gains
    and package version that produced it."""
    claims: dict[str, Any] = {}
    for name in CLAIMS:
        evaluated = [(c, table[c][name]) for c in table if table[c][name].holds is not None]
        held = sum(1 for _, v in evaluated if v.holds)
        claims[name] = {
            "holds": held,
            "of": len(evaluated),
            "share": held / len(evaluated) if evaluated else None,
            "not_evaluated": len(table) - len(evaluated),
            "fails": [{"condition": c, "reason": v.reason} for c, v in evaluated if not v.holds],
        }
    diverged = [
        {"condition": c, "method": m, "status": r["status"], "reason": r.get("reason")}
        for c, runs in results.items()
        for m, r in runs.items()
        if r["status"] != "ok"
    ]
    return {
        "envelope": env.name,
        "periods": env.periods,
        "methods": list(env.methods),
        "conditions": len(env.conditions),
        "claims": claims,
        "diverged": diverged,
        "by_condition": {c: {name: v.holds for name, v in cl.items()} for c, cl in table.items()},
        "digests": {c: dict(d) for c, d in (digests or {}).items()},
    }


def write_outputs(
    env: Envelope,
    out: Path,
    results: Mapping[str, Mapping[str, Mapping[str, Any]]],
    figures: bool = True,
    digests: Mapping[str, Mapping[str, str]] | None = None,
) -> dict[str, Any]:
    """Write ``envelope.csv``, ``claims.json`` and (``figures``) the figures; returns the claims."""
    rows = [row(env, c, m, results[c.name][m]) for c in env.conditions for m in env.methods]
    atomic_write_text(out / "envelope.csv", csv_text(env, rows))
    table = verdicts(env, results)
    summary = claims_summary(env, results, table, digests)
    dump_json(out / "claims.json", summary)
    if figures:
        plot_by_factor(env, rows, out / "rms20_by_factor.png")
        plot_claims_map(env, table, out / "claims_map.png")
    return summary


def _level_value(v: Any) -> float | str:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def plot_by_factor(env: Envelope, rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """RMS at period 20 (or the last period if shorter) against each factor's levels, per law."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wiping.analysis.figures import save

    metric = "rms_20" if env.periods >= 20 else "rms_last"
    keys = env.factor_keys
    ncol = min(len(keys), 4)
    nrow = -(-len(keys) // ncol)
    fig, axes = plt.subplots(
        nrow, ncol, figsize=(3.6 * ncol, 3.0 * nrow), squeeze=False, constrained_layout=True
    )
    colours = {m: f"C{i}" for i, m in enumerate(env.methods)}
    for ax, key in zip(axes.flat, keys, strict=False):
        levels = next(lv for k, lv in env.factors if k == key)
        order = {str(_level_value(lv)): i for i, lv in enumerate(levels)}
        for m in env.methods:
            mine = [r for r in rows if r["method"] == m]
            line = [
                r
                for r in mine
                if r["kind"] == "nominal"
                or (r["kind"] == "factor" and r["condition"].startswith(f"{key}="))
            ]
            others = [r for r in mine if r not in line]
            line.sort(key=lambda r: order.get(str(_level_value(r[key])), 0))
            xs = [order.get(str(_level_value(r[key])), np.nan) for r in line]
            ys = [np.nan if r[metric] is None else r[metric] for r in line]
            ax.plot(xs, ys, "o-", color=colours[m], ms=4, label=m)
            ox = [order.get(str(_level_value(r[key])), np.nan) for r in others]
            oy = [np.nan if r[metric] is None else r[metric] for r in others]
            ax.plot(ox, oy, "o", mfc="none", color=colours[m], ms=5, alpha=0.6)
        ax.set_xticks(range(len(levels)), [str(_level_value(lv)) for lv in levels])
        ax.set_yscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel(f"{metric} (N)")
        ax.axhline(0.5, color="k", ls=":", lw=0.8)
    for ax in list(axes.flat)[len(keys) :]:
        ax.set_visible(False)
    axes.flat[0].legend(
        fontsize=7, title="filled: one factor; open: other conditions", title_fontsize=6
    )
    fig.suptitle(f"envelope {env.name}: force RMS at period {20 if metric == 'rms_20' else 'K'}")
    return save(fig, path)


def plot_claims_map(env: Envelope, table: Mapping[str, Mapping[str, Verdict]], path: Path) -> Path:
    """Conditions × claims: green holds, red fails, grey not evaluated."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    from wiping.analysis.figures import save

    names = list(CLAIMS)
    conds = list(table)
    grid = np.array(
        [[{True: 2, False: 0, None: 1}[table[c][n].holds] for n in names] for c in conds]
    )
    fig, ax = plt.subplots(
        figsize=(1.0 + 0.75 * len(names), 1.2 + 0.28 * len(conds)), constrained_layout=True
    )
    cmap = ListedColormap(["#d9534f", "#cccccc", "#5cb85c"])
    ax.imshow(grid, cmap=cmap, vmin=0, vmax=2, aspect="auto")
    ax.set_xticks(range(len(names)), names, rotation=40, ha="right", fontsize=7)
    ax.set_yticks(range(len(conds)), conds, fontsize=7)
    ax.set_xticks(np.arange(len(names) + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(len(conds) + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="w", lw=1)
    ax.tick_params(which="minor", length=0)
    ax.set_title(f"envelope {env.name}: Fig. 4 claims (green holds, red fails)", fontsize=8)
    return save(fig, path)
