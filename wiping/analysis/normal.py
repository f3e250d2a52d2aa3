"""Per-period metrics of surface-normal following (pure functions of a run's series).

All against the table's *true* normal n at the pad's contact point (``normal_true``, from the
surface's formulas at the foot point of the pad's centre; the controller never sees it):

* ``normal_force_rms_per_period``: RMS of F · n − F0(φ), F the simulator's contact force;
* ``tool_axis_error_deg_per_period``: RMS of the angle between the tool axis (flange toward the
  pad, reversed) and n, deg;
* ``normal_estimate_error_deg_per_period``: RMS of the angle between the estimate n̂ (the force
  laws' direction) and n, deg;
* ``learned_normal_error_deg_per_period``: the same for the DMP's learned normal n(r) (eq. (25));
* ``contact_fraction_per_period``: share of samples with F · n > 0.05 N;

and with the flat pad (the series ``normal_face``, the normal of the least-squares plane of the
table under the face, :func:`wiping.scene.face.face_plane_normal`):

* ``tool_axis_error_face_deg_per_period``: RMS of the angle between the tool axis and that
  normal, deg: what a rigid face can align with where the table curves over its length (the
  normal under the face's centre is then out of its reach).

Periods are the DMP's adaptation periods 1..K (the last one may be partial for a run that
stopped early), as in :mod:`wiping.analysis.metrics`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wiping.analysis.periods import per_period

CONTACT_N = 0.05
"""Normal force above which a sample counts as in contact, N (as :func:`wiping.analysis.metrics.
contact_fraction`)."""


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between the rows of two arrays of unit vectors, deg."""
    c = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    ret: np.ndarray = np.degrees(np.arccos(c))
    return ret


def normal_metrics(series: dict[str, np.ndarray]) -> dict[str, Any]:
    """The metrics of the module docstring, plus their last-period values."""
    s = series
    period, n_true = s["period"], s["normal_true"]
    fn = np.sum(s["force_true"] * n_true, axis=1)
    out: dict[str, Any] = {
        "normal_force_rms_per_period": per_period(period, fn - s["force_ref"]),
        "tool_axis_error_deg_per_period": per_period(period, angle_deg(-s["tool_axis"], n_true)),
        "normal_estimate_error_deg_per_period": per_period(
            period, angle_deg(s["normal_est"], n_true)
        ),
        "learned_normal_error_deg_per_period": per_period(
            period, angle_deg(s["normal_dmp"], n_true)
        ),
        "contact_fraction_per_period": per_period(period, (fn > CONTACT_N).astype(float), "mean"),
    }
    if "normal_face" in s:
        out["tool_axis_error_face_deg_per_period"] = per_period(
            period, angle_deg(-s["tool_axis"], s["normal_face"])
        )
    for key in list(out):
        values = out[key]
        out[key.replace("_per_period", "_last_period")] = values[-1] if values else None
    return out
