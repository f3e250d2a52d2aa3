"""Metrics of a run, computed from its time series (pure functions, no simulation).

Periods are the DMP's: sample i belongs to period ``period[i]``; adaptation periods are
numbered from 1 (demonstration periods before them are ≤ 0). Forces are the simulator's
true contact force (``mj_contactForce``), not the noisy sensor, unless stated.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi


def force_rms_per_period(
    period: np.ndarray, force: np.ndarray, force_ref: np.ndarray
) -> list[float]:
    """RMS of F − F0 in each adaptation period 1..K (K = the last period with samples; for a
    run that stopped early the last entry covers a partial period)."""
    k_max = int(period.max()) if period.size else 0
    out: list[float] = []
    for k in range(1, k_max + 1):
        sel = period == k
        if not np.any(sel):
            break
        err = force[sel] - force_ref[sel]
        out.append(float(np.sqrt(np.mean(err * err))))
    return out


def periods_to(rms: list[float], threshold: float = 1.0) -> int | None:
    """First period (1-based) whose RMS is below ``threshold``, or ``None``."""
    for k, v in enumerate(rms, start=1):
        if v < threshold:
            return k
    return None


def contact_fraction(period: np.ndarray, force: np.ndarray, threshold_n: float = 0.05) -> float:
    """Share of samples in contact (true force > threshold) from the first contact on,
    over the adaptation periods."""
    sel = period >= 1
    f = force[sel]
    touching = f > threshold_n
    if not np.any(touching):
        return 0.0
    first = int(np.argmax(touching))
    return float(np.mean(touching[first:]))


def hysteresis(
    x: np.ndarray,
    xd: np.ndarray,
    force: np.ndarray,
    *,
    center: float,
    half_stroke: float,
    bins: int = 16,
    central: float = 0.8,
) -> float | None:
    """Mean over the central ``central`` share of the stroke of |F_up(x) − F_down(x)|.

    The samples (usually the last period) are split by the direction of motion (ẋ > 0 or
    < 0) and binned in x; F_up and F_down are the mean forces per bin. ``None`` when a bin
    has no samples in one of the directions.
    """
    lo, hi = center - central * half_stroke, center + central * half_stroke
    edges = np.linspace(lo, hi, bins + 1)
    diffs = []
    for a, b in itertools.pairwise(edges):
        in_bin = (x >= a) & (x < b)
        up = in_bin & (xd > 0)
        down = in_bin & (xd < 0)
        if not np.any(up) or not np.any(down):
            return None
        diffs.append(abs(float(force[up].mean()) - float(force[down].mean())))
    return float(np.mean(diffs))


def path_by_phase(phase: np.ndarray, values: np.ndarray, bins: int = 72) -> np.ndarray:
    """Mean of ``values`` in ``bins`` equal phase bins over [0, 2π) (NaN for empty bins)."""
    idx = np.minimum((np.mod(phase, TWO_PI) / TWO_PI * bins).astype(int), bins - 1)
    sums = np.bincount(idx, weights=values, minlength=bins)
    counts = np.bincount(idx, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / counts


@dataclass(frozen=True)
class PathChange:
    """How a coached path changed between two periods."""

    largest_m: float
    """Largest |Δx(φ)| (m), signed value in ``largest_signed_m``."""
    largest_signed_m: float
    phase_rad: float
    """Phase of the largest change (bin centre, rad in [0, 2π))."""
    share_outside: float
    """Share of ∫|Δx| dφ lying more than ``window`` rad from ``phase_rad``."""


def path_change(before: np.ndarray, after: np.ndarray, *, window: float = 0.8) -> PathChange:
    """Compare two phase-binned paths (from :func:`path_by_phase`, equal bins).

    Δ(φ) = after − before; the largest |Δ|, its phase, and the share of ∫|Δ| dφ lying more
    than ``window`` rad (circular distance) from that phase.
    """
    bins = before.shape[0]
    delta = after - before
    mag = np.abs(delta)
    i = int(np.nanargmax(mag))
    centers = (np.arange(bins) + 0.5) * TWO_PI / bins
    dist = np.abs(np.angle(np.exp(1j * (centers - centers[i]))))
    total = float(np.nansum(mag))
    outside = float(np.nansum(mag[dist > window]))
    return PathChange(
        largest_m=float(mag[i]),
        largest_signed_m=float(delta[i]),
        phase_rad=float(centers[i]),
        share_outside=outside / total if total > 0 else 0.0,
    )


def drift_per_period(paths: list[np.ndarray]) -> list[float]:
    """max_φ |x_k(φ) − x_{k−1}(φ)| for consecutive phase-binned paths."""
    return [float(np.nanmax(np.abs(b - a))) for a, b in itertools.pairwise(paths)]
