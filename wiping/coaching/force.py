"""Force coaching, eqs. (17)–(18): the tutor's push reshapes part of the path.

On the coached DOF (x, along the stroke, in the paper) the DMP weights are updated with
an external error proportional to the force the tutor applies::

    (17)  e = C(input)          e = 0 means no learning: the robot repeats its path
    (18)  e = kF · F_human

The F/T sensor measures the tutor's push together with the contact forces. They are
separated by direction (only the component along the coached axis is used; the normal
force adapts another DOF) and by a dead zone that ignores friction and inertial forces::

    F_human = sign(F_c) · max(|F_c| − F_dz, 0)

with F_c = force · axis the measured force along the coached axis and F_dz the dead zone
(3–5 N; the sliding friction is μ·F0 ≈ 1.8 N at μ = 0.3, F0 = 6 N). Subtracting the dead
zone, rather than gating on it, keeps e continuous.

**Smooth in phase.** The error of eq. (18) is spread over the kernels with a footprint of
phase width σ = ``spread_rad`` (eq. (7b), :meth:`wiping.dmp.PeriodicDMP.set_error_footprint`):
a push moves the weights of a smooth neighbourhood of kernels around the phase where it acts,
not only the one or two nearest, so the learned change of the path is a smooth bump rather
than one as narrow as the kernels (σ_k = 1/√h = 0.126 rad). The spread is symmetric in phase,
so unlike a low-pass filter on e it adds no lag. ``docs/method.md`` (section 7) has the
reasoning and the measured effect.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation
from wiping.errors import ConfigError
from wiping.util.validation import check_range, check_vector

if TYPE_CHECKING:
    from wiping.dmp.primitive import PeriodicDMP


def dead_zone(value: float, width: float) -> float:
    """``sign(v) · max(|v| − width, 0)``."""
    if value > width:
        return value - width
    if value < -width:
        return value + width
    return 0.0


@dataclass(frozen=True)
class ForceCoachingGains:
    """Gains of eq. (18); also the scenario's ``gains.force_coaching`` section.

    Attributes:
        kF: gain, m/N, in [0, 10] (e is in the forcing term's units, those of y).
        dead_zone_n: dead zone F_dz, N, in [0, 50].
        spread_rad: phase width σ of the error's footprint on the kernels (eq. 7b), rad, in
            [0, 3.14]; 0 applies e through the kernels' own Γ (plain eq. (7)).
    """

    kF: float = 0.065
    dead_zone_n: float = 4.0
    spread_rad: float = 0.25

    def __post_init__(self) -> None:
        check_range("kF", self.kF, 0.0, 10.0)
        check_range("dead_zone_n", self.dead_zone_n, 0.0, 50.0)
        check_range("spread_rad", self.spread_rad, 0.0, 3.14)


class ForceCoaching(AdaptationLaw):
    """Eq. (18) on DMP DOF ``dof`` (default 0 = x) from the force along ``axis`` (world, unit); the
    error is in the forcing term's units (m), so kF is in m/N."""

    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "force_coaching"

    def __init__(
        self,
        gains: ForceCoachingGains | None = None,
        dof: int = 0,
        axis: Sequence[float] = (1.0, 0.0, 0.0),
    ) -> None:
        super().__init__(dof)
        self.gains = ForceCoachingGains() if gains is None else gains
        a = check_vector("axis", axis, 3)
        if not math.isclose(float(np.linalg.norm(a)), 1.0, rel_tol=1e-9):
            raise ConfigError(f"axis must be a unit vector, got {a.tolist()}")
        self.axis = a

    def start(self, dmp: PeriodicDMP) -> None:
        """Take the DOF over (:meth:`AdaptationLaw.start`) and give it the error footprint of
        ``gains.spread_rad`` (eq. 7b)."""
        super().start(dmp)
        spread = self.gains.spread_rad
        dmp.set_error_footprint([self.dof], spread if spread > 0.0 else None)

    def step(self, obs: Observation) -> LawStep:
        f_h = dead_zone(float(obs.force @ self.axis), self.gains.dead_zone_n)
        return LawStep(error=self.gains.kF * f_h, signal=f_h)
