"""Benchmarks behind ``wiping bench``: each area module exposes ``run() -> dict[str, float]``.

Figures are medians (or minima over chunks) of repeated measurements taken in one
process, so ratios between them are meaningful on a shared machine even when the
absolute numbers drift.
"""

from __future__ import annotations

import importlib
import importlib.util
import shutil
from typing import Any

AREAS = ("cell", "dmp", "runner", "envelope", "perception", "env", "coverage", "instructions")
"""The benchmark areas, one module each."""
OPTIONAL = {"env": "gymnasium"}
"""Areas that need an optional extra (``rl``), and the package they import: without it a run of
every area skips them."""
PROGRAMS = {"instructions": ("valgrind", "callgrind_annotate")}
"""Areas that need programs (a system package): without them a run of every area skips them."""


LONG = ("runner",)
"""Areas whose ``run`` takes ``long=True`` for figures that need long runs (``--long``)."""


def run_all(only: str | None = None, long: bool = False) -> dict[str, Any]:
    """Run the benchmarks of every area (or only one) and merge their figures; ``long`` adds
    the long-run figures of the areas in :data:`LONG`."""
    out: dict[str, Any] = {}
    for area in AREAS if only is None else (only,):
        if only is None and area in OPTIONAL and importlib.util.find_spec(OPTIONAL[area]) is None:
            continue  # its extra is not installed; ``--only`` says so
        if only is None and any(shutil.which(p) is None for p in PROGRAMS.get(area, ())):
            continue  # likewise
        module = importlib.import_module(f"wiping.benchmarks.{area}")
        out.update(module.run(long=True) if long and area in LONG else module.run())
    return out
