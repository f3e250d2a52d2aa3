"""Cutting a run's series into the DMP's periods: the leaf the other metrics build on.

Sample i belongs to period ``period[i]``; adaptation periods are numbered from 1 (demonstration
periods before them are ≤ 0). A run that stopped early ends with a partial period.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def per_period(period: np.ndarray, values: np.ndarray, how: str = "rms") -> list[float]:
    """``how`` (``"rms"`` or ``"mean"``) of ``values`` in each adaptation period 1..K (K = the
    last period with samples; the series stops at the first period without any)."""
    k_max = int(period.max()) if period.size else 0
    out: list[float] = []
    for k in range(1, k_max + 1):
        sel = period == k
        if not np.any(sel):
            break
        v = values[sel]
        out.append(float(np.sqrt(np.mean(v * v)) if how == "rms" else np.mean(v)))
    return out


def force_rms_per_period(
    period: np.ndarray, force: np.ndarray, force_ref: np.ndarray
) -> list[float]:
    """RMS of F − F0 in each adaptation period 1..K (K = the last period with samples; for a
    run that stopped early the last entry covers a partial period)."""
    return per_period(period, force - force_ref)


def periods_to(rms: list[float], threshold: float = 1.0) -> int | None:
    """First period (1-based) whose RMS is below ``threshold``, or ``None``."""
    for k, v in enumerate(rms, start=1):
        if v < threshold:
            return k
    return None


def max_per_period(period: np.ndarray, values: np.ndarray, periods: Iterable[int]) -> list[float]:
    """max of ``values`` over the samples of each period in ``periods`` that has samples."""
    return [float(values[period == k].max()) for k in periods if np.any(period == k)]


def from_period(values: list[float], first: int) -> list[float]:
    """The entries of periods ``first``.. of a per-period list (periods count from 1)."""
    return values[first - 1 :]
