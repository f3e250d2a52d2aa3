"""Metrics of a run, computed from its time series (pure functions, no simulation).

Periods are the DMP's: sample i belongs to period ``period[i]``; adaptation periods are
numbered from 1 (demonstration periods before them are ≤ 0). Forces are the simulator's
true contact force (``mj_contactForce``), not the noisy sensor, unless stated.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from wiping.scenario import Scenario

TWO_PI = 2.0 * math.pi
HYSTERESIS_PERIODS = 5
"""Adaptation periods pooled for the hysteresis (the last ones): with Direct and Diff the
up/down difference of one period is mostly sensor noise (≈ 0.05 N); pooled, its systematic part
shows (≈ 0.02 N for Diff against ≈ 0.05 N for Direct on the 5° tilt)."""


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


# ------------------------------------------------------------------------------ per run


def run_metrics(
    scenario: Scenario, series: dict[str, np.ndarray], coached_periods: tuple[int, ...] = ()
) -> dict[str, Any]:
    """The metrics of ``metrics.json`` for one run, from its series.

    ``force_rms_per_period`` (true normal force against F0(φ), per adaptation period),
    ``hysteresis`` (central 80 % of the stroke, the samples of the last
    :data:`HYSTERESIS_PERIODS` periods pooled), ``contact_fraction``,
    ``periods_to_1N``, the last period's mean force, RMS and contact share, and for coached
    runs the path-change figures of :func:`coaching_metrics`.
    """
    s = series
    period = s["period"]
    fz = s["force_true"][:, 2]
    rms = force_rms_per_period(period, fz, s["force_ref"])
    out: dict[str, Any] = {
        "force_rms_per_period": rms,
        "hysteresis": None,
        "contact_fraction": contact_fraction(period, fz) if period.size else 0.0,
        "periods_to_1N": periods_to(rms, 1.0),
    }
    if rms:
        last = period == period.max()
        pooled = (period >= 1) & (period > period.max() - HYSTERESIS_PERIODS)
        out["hysteresis"] = hysteresis(
            s["tool_pos"][pooled, 0],
            s["tool_vel"][pooled, 0],
            fz[pooled],
            center=scenario.surface.work_x_m,
            half_stroke=scenario.task.stroke_m,
        )
        out["mean_force_last_period"] = float(np.mean(fz[last]))
        out["force_rms_last_period"] = rms[-1]
        out["contact_fraction_last_period"] = float(np.mean(fz[last] > 0.05))
    if scenario.coaching.mode != "none" and coached_periods and rms:
        out.update(coaching_metrics(series, coached_periods))
    if "camera_t" in series:
        out.update(perception_metrics(series))
    return out


def perception_metrics(series: dict[str, np.ndarray]) -> dict[str, Any]:
    """How well the camera's tracker saw the markers, over the frames in which a marker was
    visible (the ground truth of :mod:`wiping.perception.visibility`), pooled over both markers.

    ``marker_detection_error_m``: ``{"mean", "max"}`` of ‖detected − true centre‖ over the
    visible frames in which the marker was detected (``None`` when there are none);
    ``marker_detection_rate``: the share of visible frames in which it was detected;
    ``marker_visible_frames`` (marker-frames), ``camera_frames``, and
    ``marker_detections_while_hidden`` (detections in frames where the marker did not count as
    visible: mostly partly hidden ones).
    """
    truth, found = series["camera_truth"], series["camera_detected"]
    visible = series["camera_visible"].astype(bool)
    detected = np.isfinite(found[..., 0])
    seen = visible & detected
    err = np.linalg.norm(found - truth, axis=-1)[seen]
    n_visible = int(visible.sum())
    return {
        "marker_detection_error_m": (
            {"mean": float(err.mean()), "max": float(err.max())} if err.size else None
        ),
        "marker_detection_rate": float(seen.sum() / n_visible) if n_visible else None,
        "marker_visible_frames": n_visible,
        "camera_frames": int(series["camera_t"].size),
        "marker_detections_while_hidden": int((detected & ~visible).sum()),
    }


def coaching_metrics(
    series: dict[str, np.ndarray], coached_periods: tuple[int, ...]
) -> dict[str, Any]:
    """Path change, its phase and locality, drift after coaching, z-force band during it, for x
    (``path_change_m``, ...) and for y (the same keys with ``_y``: ``path_change_y_m``, ...), and
    the peak lateral force at the sensor before and after coaching (:func:`lateral_peaks`)."""
    s = series
    period = s["period"]
    last_coached = coached_periods[-1]
    if int(period.max()) <= last_coached:  # the run ended before coaching did
        return {}
    out = _path_metrics(s, coached_periods, 0, "")
    out.update(_path_metrics(s, coached_periods, 1, "_y"))
    during = np.isin(period, coached_periods)
    fz = s["force_true"][during, 2]
    out["coaching_force_z_min_n"] = float(fz.min()) if fz.size else None
    out["coaching_force_z_max_n"] = float(fz.max()) if fz.size else None
    out.update(lateral_peaks(s, coached_periods))
    return out


def _path_metrics(
    s: dict[str, np.ndarray], coached_periods: tuple[int, ...], axis: int, suffix: str
) -> dict[str, Any]:
    """:func:`path_change` of the target's ``axis`` between the period before coaching and the
    last one, and the drift from two periods after coaching on (keys with ``suffix``)."""
    period, phase, x = s["period"], s["phase"], s["target"][:, axis]
    first, last_coached = coached_periods[0], coached_periods[-1]
    k_max = int(period.max())
    before_k = max(first - 1, 1)
    paths = {
        k: path_by_phase(phase[period == k], x[period == k])
        for k in range(1, k_max + 1)
        if np.any(period == k)
    }
    change = path_change(paths[before_k], paths[k_max])
    after = [paths[k] for k in range(last_coached + 2, k_max + 1) if k in paths]
    drift = drift_per_period(after) if len(after) > 1 else []
    return {
        f"path_change{suffix}_m": change.largest_m,
        f"path_change{suffix}_signed_m": change.largest_signed_m,
        f"path_change{suffix}_phase_rad": change.phase_rad,
        f"path_change{suffix}_share_outside": change.share_outside,
        f"drift{suffix}_per_period_m": max(drift) if drift else None,
    }


def lateral_peaks(
    series: dict[str, np.ndarray], coached_periods: tuple[int, ...]
) -> dict[str, Any]:
    """Peak lateral force at the sensor: max over a period of √(F_x² + F_y²) of the measured
    force (F/T estimate, world frame), the largest over the periods before coaching
    (``lateral_force_peak_before_n``) and over those after it (``..._after_n``), and the
    per-period list (``lateral_force_peak_per_period_n``, adaptation periods 1..K).

    Before coaching it is friction plus the tool's inertia (≈ 2.2 N in ``coaching_force``); a
    learned path change that asks the arm for more than it can do shows as a peak after it.
    """
    period = series["period"]
    f = series["force_meas"]
    lateral = np.hypot(f[:, 0], f[:, 1])
    k_max = int(period.max())
    per = [
        float(lateral[period == k].max()) if np.any(period == k) else 0.0
        for k in range(1, k_max + 1)
    ]
    before = per[: coached_periods[0] - 1]
    after = per[coached_periods[-1] :]
    return {
        "lateral_force_peak_per_period_n": per,
        "lateral_force_peak_before_n": max(before) if before else None,
        "lateral_force_peak_after_n": max(after) if after else None,
    }
