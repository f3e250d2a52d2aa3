"""Per-period metrics of the flat pad's contact (``tool.pad = "flat"``; pure functions of a run's
series, :data:`wiping.runner.result.PATCH_SERIES`).

* ``contact_area_fraction_per_period``: the mean share of the face's elements in the contact
  patch, over the period's ticks (ticks off the table count 0);
* ``cop_offset_mm_per_period``: the mean distance of the centre of pressure (from the contacts)
  from the face's centre, over the period's ticks in contact, mm;
* ``cop_sensor_error_mm_per_period``: with an estimated normal (the only runs that compute the
  sensor's centre of pressure, eq. (28): ``cop_sensed_x/_y`` are 0 without), the RMS distance
  between it and the contacts', over the ticks in contact, mm.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wiping.analysis.periods import per_period


def _in_contact_mean(period: np.ndarray, values: np.ndarray, on: np.ndarray) -> list[float]:
    """Per period, the mean of ``values`` over the ticks with ``on`` (NaN when none)."""
    out = []
    for k in range(1, int(period.max(initial=0)) + 1):
        sel = (period == k) & on
        out.append(float(np.mean(values[sel])) if sel.any() else float("nan"))
    return out


def patch_metrics(series: dict[str, np.ndarray]) -> dict[str, Any]:
    """The metrics of the module docstring, plus their last-period values."""
    s = series
    period, area = s["period"], s["contact_area_fraction"]
    on = area > 0.0
    offset = 1000.0 * np.hypot(s["cop_face_x"], s["cop_face_y"])
    sensed = 1000.0 * np.hypot(
        s["cop_sensed_x"] - s["cop_face_x"], s["cop_sensed_y"] - s["cop_face_y"]
    )
    out: dict[str, Any] = {
        "contact_area_fraction_per_period": per_period(period, area, "mean"),
        "cop_offset_mm_per_period": _in_contact_mean(period, offset, on),
    }
    if np.any(s["cop_sensed_x"]) or np.any(s["cop_sensed_y"]):  # an estimated normal senses it
        out["cop_sensor_error_mm_per_period"] = [
            float(np.sqrt(v)) for v in _in_contact_mean(period, sensed**2, on)
        ]
    for key in list(out):
        values = out[key]
        out[key.replace("_per_period", "_last_period")] = values[-1] if values else None
    return out


__all__ = ["patch_metrics"]
