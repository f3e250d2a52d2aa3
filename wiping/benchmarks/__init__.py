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

from wiping.errors import ConfigError

AREAS = ("cell", "dmp", "runner", "envelope", "perception", "env", "coverage", "instructions")
"""The benchmark areas, one module each."""
OPTIONAL = {"env": "gymnasium"}
"""Areas that need an optional extra (``rl``), and the package they import: without it a run of
every area skips them."""
PROGRAMS = {"instructions": ("valgrind", "callgrind_annotate")}
"""Areas that need programs (a system package): without them a run of every area skips them."""


LONG = ("runner",)
"""Areas whose ``run`` takes ``long=True`` for figures that need long runs (``--long``)."""
SETS = ("runner",)
"""Areas whose ``run`` takes ``sets``, scenario keys changed for the measured runs (``--set``)."""


def run_all(
    only: str | None = None, long: bool = False, sets: tuple[str, ...] = ()
) -> dict[str, Any]:
    """Run the benchmarks of every area (or only one) and merge their figures; ``long`` adds
    the long-run figures of the areas in :data:`LONG`; ``sets`` (``KEY=VALUE``) change the
    scenario of the areas in :data:`SETS`, and need ``only`` to be one of them.

    Raises:
        ConfigError: ``sets`` without ``only`` in :data:`SETS`.
    """
    if sets and only not in SETS:
        raise ConfigError(f"--set needs --only {' or '.join(SETS)}, got --only {only}")
    out: dict[str, Any] = {}
    for area in AREAS if only is None else (only,):
        if only is None and area in OPTIONAL and importlib.util.find_spec(OPTIONAL[area]) is None:
            continue  # its extra is not installed; ``--only`` says so
        if only is None and any(shutil.which(p) is None for p in PROGRAMS.get(area, ())):
            continue  # likewise
        module = importlib.import_module(f"wiping.benchmarks.{area}")
        kwargs: dict[str, Any] = {"sets": sets} if sets else {}
        if long and area in LONG:
            kwargs["long"] = True
        out.update(module.run(**kwargs))
    return out
