"""Metrics of a run, computed from its time series (pure functions, no simulation).

Periods are the DMP's: sample i belongs to period ``period[i]``; adaptation periods are
numbered from 1 (demonstration periods before them are ≤ 0). Forces are the simulator's
true contact force (MuJoCo's contact sensor on the pad), not the noisy F/T sensor, unless stated.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from wiping.analysis.periods import force_rms_per_period, max_per_period, periods_to

if TYPE_CHECKING:
    from wiping.config.scenario import Scenario

TWO_PI = 2.0 * math.pi
HYSTERESIS_PERIODS = 5
"""Adaptation periods pooled for the hysteresis (the last ones): with Direct and Diff the
up/down difference of one period is mostly sensor noise (≈ 0.05 N); pooled, its systematic part
shows (≈ 0.02 N for Diff against ≈ 0.05 N for Direct on the 5° tilt)."""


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
    """``values`` at the centres of ``bins`` equal phase bins over [0, 2π), interpolated linearly
    in phase between the samples (periodically; NaN for a bin without samples).

    The value at a fixed phase, not a bin's mean: two periods sampled on different phase grids
    (the tempo governor or an oscillator shifts the ticks' phases from period to period) compare
    equal where their paths are equal. (A bin's mean moves with the samples that fall into it:
    on the stroke's steep parts, by up to half a tick's travel, 0.75 mm at 0.5 Hz.)
    """
    wrapped = np.mod(phase, TWO_PI)
    idx = np.minimum((wrapped / TWO_PI * bins).astype(int), bins - 1)
    out = np.full(bins, np.nan)
    if wrapped.size < 2:
        return out
    order = np.argsort(wrapped, kind="stable")
    centers = (np.arange(bins) + 0.5) * TWO_PI / bins
    path = np.interp(centers, wrapped[order], values[order], period=TWO_PI)
    filled = np.bincount(idx, minlength=bins) > 0
    out[filled] = path[filled]
    return out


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
    ``periods_to_1N``, ``joint_speed_peak_per_period`` (the peak of the arm's fastest joint
    against its rated speed over the period's physics steps,
    :meth:`wiping.cell.WipingCell.tick_speed_ratio`: above 1 the run asked more of the arm than
    the real one gives), ``torque_saturation_fraction`` (the fraction of the physics steps of
    every recorded tick, demonstration and adaptation, in which any actuator's torque saturated
    its range, the mean of the ``torque_saturated`` series: every tick has as many steps; a
    slowed arm can still be a saturated one), the last period's mean force, RMS and
    contact share, for coached
    runs the path-change figures of :func:`coaching_metrics`, where the person's tempo is
    part of the scenario (or an oscillator drives the phase) those of :func:`tempo_metrics`, and
    the per-period figures of surface-normal following
    (:func:`wiping.analysis.normal.normal_metrics`), and the periods and strokes as executed
    under the tempo governor (:func:`wiping.analysis.ratings.ratings_metrics`).
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        # a diverged run's last samples may be huge: its metrics are then inf or NaN (JSON null)
        return _run_metrics(scenario, series, coached_periods)


def _run_metrics(
    scenario: Scenario, series: dict[str, np.ndarray], coached_periods: tuple[int, ...]
) -> dict[str, Any]:
    s = series
    period = s["period"]
    fz = s["force_true"][:, 2]
    rms = force_rms_per_period(period, fz, s["force_ref"])
    out: dict[str, Any] = {
        "force_rms_per_period": rms,
        "hysteresis": None,
        "contact_fraction": contact_fraction(period, fz) if period.size else 0.0,
        "periods_to_1N": periods_to(rms, 1.0),
        "joint_speed_peak_per_period": max_per_period(
            period, s["joint_speed_ratio"], range(1, int(period.max(initial=0)) + 1)
        ),
        "torque_saturation_fraction": (
            float(np.mean(s["torque_saturated"])) if period.size else 0.0
        ),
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
    if rms:  # what the tempo governor did (wiping.analysis.ratings)
        from wiping.analysis.ratings import ratings_metrics

        out.update(ratings_metrics(scenario, s))
    if scenario.coaching.mode != "none" and coached_periods and rms:
        out.update(coaching_metrics(series, coached_periods))
    if "camera_t" in series:
        out.update(perception_metrics(series))
    if scenario.tempo.active or scenario.dmp.phase_source == "afo":
        out.update(tempo_metrics(scenario, series))
    if "dirt_final" in s:  # the dirt layer (wiping.runner.dirt)
        from wiping.analysis.coverage import coverage_metrics

        out.update(coverage_metrics(s, s["t"]))
    if "normal_true" in s:  # surface-normal following (wiping.analysis.normal)
        from wiping.analysis.normal import normal_metrics

        out.update(normal_metrics(s))
    area = s.get("contact_area_fraction")
    if area is not None and area.any():  # the flat pad's patch (wiping.analysis.patch)
        from wiping.analysis.patch import patch_metrics

        out.update(patch_metrics(s))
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


# ------------------------------------------------------------------------------ tempo

OMEGA_DEMO_PCT = 1.0
"""Ω̂ must lock within this relative error (%) to the demonstration's frequency."""
OMEGA_LEAD_PCT = 2.0
"""... and within this one (%) to the person's new frequency after a change of tempo."""


def omega_error_pct(omega: np.ndarray, omega_true: np.ndarray) -> np.ndarray:
    """100 |Ω̂ − Ω| / Ω per sample (%)."""
    return np.asarray(100.0 * np.abs(omega - omega_true) / omega_true)


def lock_time(t: np.ndarray, error: np.ndarray, threshold: float) -> float | None:
    """How long after ``t[0]`` the error falls below ``threshold`` for good (to the last
    sample), s; ``None`` when the last sample is not below it."""
    if t.size == 0 or not error[-1] < threshold:
        return None
    above = np.nonzero(~(error < threshold))[0]
    first = 0 if above.size == 0 else int(above[-1]) + 1
    return float(t[first] - t[0])


def shape_error(
    phase: np.ndarray, x: np.ndarray, reference: Callable[[np.ndarray], np.ndarray]
) -> float:
    """max_i |x_i − x_ref(φ_i + ψ*)| (m), the path's deviation from a reference shape x_ref(θ)
    whose phase origin is free: ψ* minimises the RMS of the same difference.

    ψ* is found on a 1° grid from the path binned in phase (90 bins), then refined on the
    samples by golden-section search within ±1°. The phase origin is free because a phase
    learned by an oscillator starts where the oscillator locked, not at the demonstration's 0.
    """
    path = path_by_phase(phase, x, bins=90)
    ok = np.isfinite(path)
    centers = ((np.arange(90) + 0.5) * TWO_PI / 90)[ok]
    step = TWO_PI / 360
    shifts = np.arange(360) * step
    cost = np.mean((reference(centers[None, :] + shifts[:, None]) - path[ok]) ** 2, axis=1)
    lo = float(shifts[int(np.argmin(cost))]) - step
    hi = lo + 2 * step

    def rms2(psi: float) -> float:
        return float(np.mean((x - reference(phase + psi)) ** 2))

    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(40):  # (1 − g)^40 · 2° < 1e-8 rad
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if rms2(a) < rms2(b):
            hi = b
        else:
            lo = a
    psi = 0.5 * (lo + hi)
    return float(np.max(np.abs(x - reference(phase + psi))))


def tempo_metrics(scenario: Scenario, series: dict[str, np.ndarray]) -> dict[str, Any]:
    """How the DMP's phase follows the person's tempo (``docs/method.md``, section 11).

    ``omega_error_pct_per_demo_period`` / ``omega_error_pct_per_period``: per demonstration /
    adaptation period, the largest 100 |Ω̂ − Ω| / Ω (%), Ω the person's frequency
    (``omega_true``); ``omega_lock_1pct_demo_periods``: how long after the start of the
    demonstration Ω̂ is within :data:`OMEGA_DEMO_PCT` for good (to its end), in demonstrated
    periods; ``omega_lock_2pct_lead_periods``: the same from the start of the lead to the end of
    the run within :data:`OMEGA_LEAD_PCT`, in periods of the lead; ``shape_error_m_per_demo_period``
    / ``shape_error_m_per_period``: the :func:`shape_error` of the DMP's own x(φ) (``dmp_pos``)
    against the demonstrated stroke, per period.
    """
    from wiping.person.demonstration import Demonstration  # the stroke's nominal shape

    s, task, tempo = series, scenario.task, scenario.tempo
    period, t = s["period"], s["t"]
    err = omega_error_pct(s["omega"], s["omega_true"])
    demo = period <= 0
    present = [int(k) for k in np.unique(period)]  # a run that diverged may end in any stage
    demo_periods = [k for k in present if k <= 0]
    adapt_periods = [k for k in present if k >= 1]
    shape = Demonstration(
        stroke_m=task.stroke_m, center=(scenario.surface.work_x_m, scenario.surface.work_y_m)
    ).nominal_x

    def shapes(periods: list[int]) -> list[float]:
        x, phase = s["dmp_pos"][:, 0], s["phase"]
        return [shape_error(phase[period == k], x[period == k], shape) for k in periods]

    demo_period_s = tempo.demo_period_s or task.period_s
    lock_demo = lock_time(t[demo], err[demo], OMEGA_DEMO_PCT) if np.any(demo) else None
    lock_lead = None
    lead = period >= tempo.lead_first_period
    if tempo.lead_period_s is not None and np.any(lead):
        lock = lock_time(t[lead], err[lead], OMEGA_LEAD_PCT)
        lock_lead = None if lock is None else lock / tempo.lead_period_s
    return {
        "omega_error_pct_per_demo_period": max_per_period(period, err, demo_periods),
        "omega_error_pct_per_period": max_per_period(period, err, adapt_periods),
        "omega_lock_1pct_demo_periods": None if lock_demo is None else lock_demo / demo_period_s,
        "omega_lock_2pct_lead_periods": lock_lead,
        "shape_error_m_per_demo_period": shapes(demo_periods),
        "shape_error_m_per_period": shapes(adapt_periods),
    }
