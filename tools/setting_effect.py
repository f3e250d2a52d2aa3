"""What a setting moves: every bundled scenario run with ``--set`` keys, beside the committed ones.

Before a default changes (a cheaper physics step, another pad), the question is what it does to
the published figures. This script runs every bundled scenario (``--only``: some) on one arm with
the given ``--set`` keys (``wiping run NAME --set robot=R --set KEY=VALUE ... --no-figures``), and
prints, as a Markdown table, each scenario's headline figure (the README's, ``results.py``'s
``HEADLINES``) and its runs' peak joint speed against the rating, from the committed metrics
(``docs/results/metrics/``, the defaults) and from the new runs, with the new runs' status where
one is not ``ok``::

    python tools/setting_effect.py --set control.physics_hz=500
    python tools/setting_effect.py --set tool.pad=sphere --only steep_tilt,wavy_surface --jobs 2

The new runs' ``metrics.json`` stay in ``--out`` (default: a temporary folder, removed).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import results  # tools/results.py, beside this script

Metrics = dict[str, Any]


def run_one(wiping: str, name: str, robot: str, sets: list[str], root: Path) -> Metrics | str:
    """One scenario with the settings: its metrics, or what became of the run."""
    metrics, status = results.run_scenario(wiping, name, robot, root / name, sets)
    return status if metrics is None else metrics


def row(h: results.Headline, before: Metrics | None, after: Metrics | str) -> list[str]:
    """A table row: the figure and the peak, committed and with the settings."""
    cells = [f"`{h.scenario}`", h.what]
    for m in (before, after):
        if m is None or isinstance(m, str):
            cells += ["–", "–"]
            continue
        cells += [h.figure(m), results.num(results.scenario_peak(m))]
    if isinstance(after, str):
        cells.append(after)
    else:
        bad = sorted({str(r.get("status")) for r in after["runs"].values()} - {"ok"})
        cells.append(", ".join(bad) if bad else "ok")
    return cells


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", required=True)
    p.add_argument("--robot", default="iiwa14", choices=results.ROBOTS)
    p.add_argument("--only", default="", help="comma-separated scenario names (default: all)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", type=Path, default=None, help="keep the new runs' outputs here")
    p.add_argument("--wiping", default=str(Path(sys.executable).with_name("wiping")))
    args = p.parse_args(argv)
    names = args.only.split(",") if args.only else list(results.bundled())
    heads = [h for h in results.HEADLINES if h.scenario in names]
    with tempfile.TemporaryDirectory(prefix="wiping-setting-") as tmp:
        root = args.out or Path(tmp)
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = [
                pool.submit(run_one, args.wiping, h.scenario, args.robot, args.set, root)
                for h in heads
            ]
            rows = [
                row(h, results.load(h.scenario, args.robot), f.result())
                for h, f in zip(heads, futures, strict=True)
            ]
    with_sets = ", ".join(f"`{s}`" for s in args.set)
    header = ["scenario", "figure", "committed", "peak", f"with {with_sets}", "peak", "status"]
    print(f"{results.ROBOT_NAMES[args.robot]}; committed: the defaults ({results.METRICS.name}/)")
    print("\n".join(results.table(header, rows)))
    return 1 if any(r[-1] != "ok" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
