"""What the tempo governor did to a run: the periods as executed and the stroke as wiped.

The governor (:mod:`wiping.control.governor`) executes the DMP's phase at a share s of Ω, so a
governed period lasts longer than 2π/Ω while the path in phase stays the same. These metrics show
both halves of that claim:

* ``effective_period_s_per_period``: the wall time of each adaptation period as executed (its
  ticks times dt), against ``nominal_period_s_per_period``, 2π over the period's mean Ω;
* ``stroke_extent_m_per_period``: the peak-to-peak travel of the tool tip along the stroke
  direction in each period, against ``stroke_extent_m_demonstrated``, the same for the
  demonstration, and ``commanded_extent_m_per_period``, the same of the target the cell was given
  — a governor that shortened the stroke instead of slowing it would show here. (The tool's
  stroke can be shorter than the demonstration's for reasons that are not the governor's: with
  ``task.demo_fit = "lwr"`` the DMP's limit cycle is 2.8 % smaller than the stroke it learned,
  with ``orientation.placement = "normal"`` eq. (25) places the tip along the learned normal,
  inward at the stroke's ends of a curved table, and a joint at its position limit stops the
  tip short);
* ``phase_rate_scale_min`` and ``governor_slowdown`` (the mean effective period over the mean
  nominal one, minus 1; 0 for a run the governor did not touch).

The stroke direction is the principal axis of the demonstration's x-y path.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from wiping.runner.assembly import make_demonstration

if TYPE_CHECKING:
    from wiping.config.scenario import Scenario

TWO_PI = 2.0 * math.pi
SLOWED = 0.005
"""The ``governor_slowdown`` above which a run counts as slowed (its summary line, its figure)."""
SAMPLES_PER_PERIOD = 400
"""Samples of one demonstrated period for its extent."""


def demonstrated_stroke(scenario: Scenario) -> tuple[np.ndarray, float]:
    """The stroke direction (a unit x-y vector, the principal axis of the demonstration's path)
    and the demonstration's mean peak-to-peak extent along it per period, m."""
    demo = make_demonstration(scenario)
    periods = max(scenario.task.demo_periods, 1)
    t = np.linspace(0.0, periods * demo.period_s, periods * SAMPLES_PER_PERIOD, endpoint=False)
    xy = np.array([demo.sample(float(ti))[0][:2] for ti in t])
    axis = principal_axis(xy)
    along = (xy @ axis).reshape(periods, SAMPLES_PER_PERIOD)
    return axis, float(np.mean(np.ptp(along, axis=1)))


def principal_axis(xy: np.ndarray) -> np.ndarray:
    """The unit direction of the largest spread of the points ``xy`` (shape (k, 2)), sign fixed so
    that its largest component is positive."""
    centred = xy - xy.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[0]
    out: np.ndarray = axis if axis[np.argmax(np.abs(axis))] > 0 else -axis
    return out


def ratings_metrics(scenario: Scenario, series: dict[str, np.ndarray]) -> dict[str, Any]:
    """The metrics of the module docstring for one run's series."""
    period, t = series["period"], series["t"]
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0 / scenario.control.task_hz
    axis, demo_extent = demonstrated_stroke(scenario)
    along = series["tool_pos"][:, :2] @ axis
    commanded = series["target"][:, :2] @ axis
    effective, nominal, extent, target = [], [], [], []
    for k in range(1, int(period.max(initial=0)) + 1):
        sel = period == k
        if not np.any(sel):
            break
        effective.append(float(np.count_nonzero(sel)) * dt)
        omega = float(np.mean(series["omega"][sel]))
        nominal.append(TWO_PI / omega if omega > 0.0 else math.nan)  # no Ω recorded: unknown
        extent.append(float(np.ptp(along[sel])))
        target.append(float(np.ptp(commanded[sel])))
    scale = series["phase_rate_scale"][period >= 1]
    slowdown = sum(effective) / sum(nominal) - 1.0 if effective else 0.0
    return {
        "effective_period_s_per_period": effective,
        "nominal_period_s_per_period": nominal,
        "stroke_extent_m_per_period": extent,
        "stroke_extent_m_demonstrated": demo_extent,
        "commanded_extent_m_per_period": target,
        "phase_rate_scale_min": float(scale.min()) if scale.size else 1.0,
        "governor_slowdown": slowdown,
    }


def governor_note(metrics: dict[str, Any]) -> str | None:
    """The run summary's one line when the governor slowed a run (its mean period longer than
    the nominal by more than 0.5 %), else ``None``."""
    nominal = metrics.get("nominal_period_s_per_period") or []
    effective = metrics.get("effective_period_s_per_period") or []
    slowdown = metrics.get("governor_slowdown", 0.0)
    if not nominal or not slowdown > SLOWED:
        return None
    mean_eff, mean_nom = float(np.mean(effective)), float(np.mean(nominal))
    return (
        f"the tempo governor kept the joints within their ratings: mean period {mean_eff:.2f} s "
        f"against {mean_nom:.2f} s asked (+{100.0 * slowdown:.0f} %), phase rate down to "
        f"{metrics['phase_rate_scale_min']:.2f} of Ω"
    )
