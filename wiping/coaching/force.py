"""Force coaching, eqs. (17)–(18): the tutor's push reshapes part of the path.

On the coached DOF (x, along the stroke, in the paper) the DMP weights are updated with
an external error proportional to the force the tutor applies::

    (17)  e = C(input)          e = 0 means no learning: the robot repeats its path
    (18)  e = kF · F_human

The F/T sensor measures the tutor's push together with the contact forces. They are
separated by direction (only the coached axis' component is used; the normal force
adapts the z DOF) and by a dead zone that ignores friction and inertial forces::

    F_human = sign(F_c) · max(|F_c| − F_dz, 0)

with F_c the measured force on the coached axis and F_dz the dead zone (3–5 N; the
sliding friction is μ·F0 ≈ 1.8 N at μ = 0.3, F0 = 6 N). Subtracting the dead zone,
rather than gating on it, keeps e continuous.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wiping._validation import check_nonnegative
from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation


def dead_zone(value: float, width: float) -> float:
    """``sign(v) · max(|v| − width, 0)``."""
    if value > width:
        return value - width
    if value < -width:
        return value + width
    return 0.0


@dataclass
class ForceCoaching(AdaptationLaw):
    """Eq. (18) on DOF ``dof`` (default 0 = x). ``kF`` in 1/N, ``dead_zone_n`` in N."""

    dof: int = 0
    kF: float = 0.06
    dead_zone_n: float = 4.0
    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "force_coaching"

    def __post_init__(self) -> None:
        check_nonnegative("kF", self.kF)
        check_nonnegative("dead_zone_n", self.dead_zone_n)

    def step(self, obs: Observation) -> LawStep:
        f_h = dead_zone(float(obs.force[self.dof]), self.dead_zone_n)
        return LawStep(error=self.kF * f_h, signal=f_h)
