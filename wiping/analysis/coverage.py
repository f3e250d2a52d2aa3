"""How much of the dirt layer a run wiped off (scenario section ``coverage``).

The runner leaves the maps in the run's series (:func:`wiping.runner.dirt.wipe`); this reads
them. A cell is clean when its dirt is below :data:`~wiping.scene.dirt.CLEAN_LEVEL` (0.1).
``coverage_per_period`` is the clean share of the target at the end of each adaptation period,
``coverage_final`` at the end, ``dirt_remaining`` the target's mean dirt at the end and
``time_to_95pct_s`` the run time at which the clean share first reached :data:`COVERAGE_GOAL`
(95 %; ``None`` if never).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wiping.scene.dirt import CLEAN_LEVEL

COVERAGE_GOAL = 0.95
"""The clean share ``time_to_95pct_s`` waits for."""


def coverage_metrics(arrays: dict[str, np.ndarray], t: np.ndarray) -> dict[str, Any]:
    """``coverage_per_period``, ``coverage_final``, ``dirt_remaining``, ``time_to_95pct_s`` and
    ``coverage_cells`` (the target's cell count) from the arrays of
    :func:`wiping.runner.dirt.replay` (a run's series after :func:`wiping.runner.dirt.wipe`), ``t``
    the run time of each tick."""
    target = arrays["dirt_target"].astype(bool)
    n_target = int(target.sum())
    per_period = [
        float(np.mean(m[target] < CLEAN_LEVEL)) if n_target else 0.0 for m in arrays["dirt_maps"]
    ]
    final = arrays["dirt_final"]
    cov = arrays["coverage"]
    reached = np.flatnonzero(cov >= COVERAGE_GOAL)
    return {
        "coverage_per_period": per_period,
        "coverage_final": float(np.mean(final[target] < CLEAN_LEVEL)) if n_target else 0.0,
        "dirt_remaining": float(np.mean(final[target])) if n_target else 1.0,
        "time_to_95pct_s": float(t[reached[0]]) if reached.size else None,
        "coverage_cells": n_target,
    }
