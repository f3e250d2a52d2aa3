"""Velocity-resolved force adaptation, the paper's baseline (its reference [11]), eqs. (10)–(13).

A new position reference is integrated from the force error and then *learned* by the
DMP through eqs. (6)–(9); the robot follows the DMP output::

    (12)  ẏ_r   = s · ( kp (F0 − F) + kd d/dt(F0 − F) )
    (13)  y_ref = y0 + s · ( ∫ kp (F0 − F) dt + kd (F0 − F) )

With ``kd = 0`` these are eqs. (10)–(11). F is the force along the controlled direction and
``s = −1`` (the DOF points away from the surface, :data:`~wiping.adaptation.base.SIGN`): too
little force (F < F0) must lower the tool. It is pure feedback, so it lags: on a slope the
force differs between moving up and down it (hysteresis, Fig. 3) and the error does not
shrink from period to period.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wiping.adaptation.base import SIGN, AdaptationLaw, LawStep, Mode, Observation
from wiping.adaptation.filters import StateVariableFilter
from wiping.util.validation import check_range


@dataclass(frozen=True)
class VelocityResolvedGains:
    """Gains of eqs. (10)–(13); also the scenario's ``gains.velocity_resolved`` section.

    Attributes:
        kp: integral gain, m/(N·s), in [0, 1]. The default is the fair gain of ``wiping sweep``
            (half the critical gain; ``docs/method.md``).
        kd: proportional gain of eq. (13), m/N, in [0, 1].
        filter_hz: cut-off of the state-variable filter that differentiates the error (for kd
            and ÿ_r), Hz, in (0, 100].
    """

    kp: float = 0.01
    kd: float = 0.0
    filter_hz: float = 10.0

    def __post_init__(self) -> None:
        check_range("kp", self.kp, 0.0, 1.0)
        check_range("kd", self.kd, 0.0, 1.0)
        check_range("filter_hz", self.filter_hz, 0.0, 100.0, lo_open=True)


class VelocityResolved(AdaptationLaw):
    """Eqs. (10)–(13) on DMP DOF ``dof``."""

    mode: ClassVar[Mode] = "learn"
    name: ClassVar[str] = "velocity_resolved"

    def __init__(self, gains: VelocityResolvedGains | None = None, dof: int = 2) -> None:
        super().__init__(dof)
        self.gains = VelocityResolvedGains() if gains is None else gains
        self._rate_filter = StateVariableFilter(self.gains.filter_hz)
        self._integral = 0.0
        self._y0 = 0.0
        self._primed = False

    def reset(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:
        self._y0 = y0
        self._integral = 0.0
        self._primed = False

    def step(self, obs: Observation) -> LawStep:
        """Eqs. (12)–(13) for this tick; the error's filter starts at the first error, at rest
        (no derivative kick on the first tick)."""
        err = obs.force_ref - obs.normal_force()
        g = self.gains
        if not self._primed:
            self._rate_filter.reset(err)
            self._primed = True
        self._integral += g.kp * err * obs.dt
        y_ref = self._y0 + SIGN * (self._integral + g.kd * err)
        # ẏ_r of eq. (12); the derivative of the (filtered) error for kd, and ÿ_r, come
        # from a state-variable filter so that noise is not differentiated raw.
        rf = self._rate_filter
        rf.update(err, obs.dt)
        yd_ref = SIGN * (g.kp * err + g.kd * rf.rate)
        ydd_ref = SIGN * (g.kp * rf.rate + g.kd * rf.accel)
        return LawStep(reference=(y_ref, yd_ref, ydd_ref), signal=err)
