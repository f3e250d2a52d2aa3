"""The operating envelope: the Fig. 4 comparison over many conditions, run on Dask.

``wiping envelope [ENVELOPE.toml] [--out DIR] [--scheduler ADDRESS] [--workers N] [--periods K]``
runs every method of an envelope file's base scenario in every condition of its design
(:mod:`~wiping.envelope.spec`) on a Dask cluster (:mod:`~wiping.envelope.engine`), caches each run
under ``DIR/runs/``, and writes ``DIR/envelope.csv``, ``DIR/claims.json`` and the figures
(:mod:`~wiping.envelope.report`): for each Fig. 4 claim (:mod:`~wiping.envelope.claims`) in how
many conditions it holds, and where it fails, with the reason.

Order of the checks: the envelope file (keys, levels, every condition), then the output folder,
then the scheduler; a problem with any of them stops the command before a run starts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from wiping.envelope.engine import Cache, Engine, Job, Result
from wiping.envelope.spec import Condition, Envelope, load_envelope
from wiping.util.atomic import atomic_write_text

__all__ = [
    "Condition",
    "Envelope",
    "check_writable",
    "envelope_jobs",
    "load_envelope",
    "run_envelope",
]


def envelope_jobs(env: Envelope) -> list[tuple[Condition, str, Job]]:
    """One job per condition × method, in the design's order."""
    out = []
    for c in env.conditions:
        for m in env.methods:
            sc = replace(c.scenario, methods=[m])
            out.append((c, m, Job(sc, m, group=c.name)))
    return out


def check_writable(out: Path) -> None:
    """Check ``out`` as an output folder (:func:`wiping.app.folders.check_folder`: one-line
    :class:`~wiping.errors.WipingError`), create it and write (then remove) a probe file in it."""
    from wiping.app.folders import check_folder

    check_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    probe = out / ".write-probe"
    atomic_write_text(probe, "")
    probe.unlink()


def run_envelope(
    env: Envelope,
    out: Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    quiet: bool = False,
    figures: bool = True,
    engine: Engine | None = None,
    on_done: Callable[[Job, Result], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) ``env`` into ``out``; returns the content of ``claims.json``.

    ``engine`` is an open :class:`~wiping.envelope.engine.Engine` to use; without one a new one is
    opened from ``scheduler`` and ``workers`` (and closed at the end). ``on_done`` is called with
    every job computed (not read from the cache) as it finishes.
    """
    from wiping.envelope.report import write_outputs

    check_writable(out)
    jobs = envelope_jobs(env)
    cache = Cache(out)
    label = f"envelope {env.name}"
    todo = [j for _, _, j in jobs]
    if engine is None:
        with Engine(scheduler, workers) as eng:
            done = eng.run(todo, cache, label=label, quiet=quiet, on_done=on_done)
    else:
        done = engine.run(todo, cache, label=label, quiet=quiet, on_done=on_done)
    results: dict[str, dict[str, Result]] = {}
    digests: dict[str, dict[str, str]] = {}
    for c, m, j in jobs:
        results.setdefault(c.name, {})[m] = done[j.digest]
        digests.setdefault(c.name, {})[m] = j.digest
    return write_outputs(env, out, results, figures=figures, digests=digests)


def format_claims(summary: dict[str, Any]) -> str:
    """Claims held x/y, one line each, and the runs that did not end ok."""
    lines = [
        f"envelope {summary['envelope']}: {summary['conditions']} conditions, "
        f"{summary['periods']} periods"
    ]
    for name, c in summary["claims"].items():
        share = "-" if c["share"] is None else f"{100 * c['share']:.0f} %"
        lines.append(f"  {name:28s} {c['holds']:3d}/{c['of']:<3d} {share:>6s}")
        for f in c["fails"]:
            lines.append(f"      fails at {f['condition']}: {f['reason']}")
    for d in summary["diverged"]:
        lines.append(f"  {d['method']} {d['status']} at {d['condition']}: {d['reason']}")
    return "\n".join(lines)
