"""Gesture coaching, eq. (19): a pointing hand, seen as two markers, pushes the path away.

With p the distance (m) from the tool to the closest marker and p1z, p2z the heights of
the two markers (the hand's orientation selects the direction)::

    (19)  e = 0                          if p > 0.1
          e = +(0.001/p² − 0.1) / 40     if p ≤ 0.1 and p1z > p2z
          e = −(0.001/p² − 0.1) / 40     otherwise

The printed third branch reads (−0.001/p² − 0.1)/40, which jumps from 0 to −0.005 at
p = 0.1 m; the mirrored form above is continuous there and is taken as the intended one.
For very small p the magnitude is saturated at ``p_min`` (the 1/p² term is unbounded).
A ``gain`` scales e for DMPs whose kernel count or P differ from the paper's.

The markers come from the tutor's script (``coaching.perception = "oracle"``) or from the
camera's tracker (``"camera"``, :mod:`wiping.perception`), which reports a marker it has lost as
NaN: without both markers the hand's orientation is unknown, and e = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation
from wiping.errors import ConfigError
from wiping.util.validation import check_range

RADIUS_M = 0.1
"""Distance beyond which a gesture has no effect (eq. 19)."""


def gesture_error(p: float, up: bool, p_min: float = 0.01) -> float:
    """Eq. (19) with the continuity fix; ``up`` is ``p1z > p2z``."""
    if p > RADIUS_M:
        return 0.0
    p = max(p, p_min)
    mag = (0.001 / (p * p) - 0.1) / 40.0
    return mag if up else -mag


@dataclass(frozen=True)
class GestureGains:
    """Gains of eq. (19); also the scenario's ``gains.gesture`` section.

    Attributes:
        gain: scale of e, in (0, 1e4] (eq. (19) is written for the paper's P and kernel count).
        p_min: the distance below which |e| saturates, m, in (0, 0.1).
    """

    gain: float = 10.0
    p_min: float = 0.01

    def __post_init__(self) -> None:
        check_range("gain", self.gain, 0.0, 1e4, lo_open=True)
        check_range("p_min", self.p_min, 0.0, RADIUS_M, lo_open=True, hi_open=True)


class GestureCoaching(AdaptationLaw):
    """Eq. (19) on DMP DOF ``dof`` (default 0 = x) from two markers in ``Observation.markers``."""

    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "gesture_coaching"

    def __init__(self, gains: GestureGains | None = None, dof: int = 0) -> None:
        super().__init__(dof)
        self.gains = GestureGains() if gains is None else gains

    def step(self, obs: Observation) -> LawStep:
        m = obs.markers
        if m is None or m.shape[0] < 2:
            raise ConfigError("gesture coaching needs two markers (marker1, marker2) in the scene")
        if not np.isfinite(m[:2]).all():  # the tracker lost one: no gesture is seen
            return LawStep(error=0.0, signal=math.inf)
        d = np.linalg.norm(m[:2] - obs.tool_pos, axis=1)
        p = float(d.min())
        g = self.gains
        e = g.gain * gesture_error(p, up=bool(m[0, 2] > m[1, 2]), p_min=g.p_min)
        return LawStep(error=e, signal=p)
