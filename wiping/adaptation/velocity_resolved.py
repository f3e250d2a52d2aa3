"""Velocity-resolved force adaptation, the paper's baseline (its reference [11]), eqs. (10)–(13).

A new position reference is integrated from the force error and then *learned* by the
DMP through eqs. (6)–(9); the robot follows the DMP output::

    (12)  ẏ_r   = s · ( kp (F0 − F) + kd d/dt(F0 − F) )
    (13)  y_ref = y0 + s · ( ∫ kp (F0 − F) dt + kd (F0 − F) )

With ``kd = 0`` these are eqs. (10)–(11). The sign ``s = −1`` holds for a z axis pointing
up out of the table: too little force (F < F0) must lower the tool. It is pure feedback,
so it lags: on a slope the force differs between moving up and down it (hysteresis,
Fig. 3) and the error does not shrink from period to period.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from wiping._validation import check_nonnegative, check_positive
from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation
from wiping.adaptation.filters import StateVariableFilter


@dataclass
class VelocityResolved(AdaptationLaw):
    """Eqs. (10)–(13). Gains: ``kp`` in m/(N·s), ``kd`` in m/N."""

    kp: float = 0.02
    kd: float = 0.0
    sign: float = -1.0
    filter_hz: float = 10.0
    mode: ClassVar[Mode] = "learn"
    name: ClassVar[str] = "velocity_resolved"
    _integral: float = field(default=0.0, init=False, repr=False)
    _y0: float = field(default=0.0, init=False, repr=False)
    _rate_filter: StateVariableFilter = field(init=False, repr=False)

    def __post_init__(self) -> None:
        check_nonnegative("kp", self.kp)
        check_nonnegative("kd", self.kd)
        check_positive("filter_hz", self.filter_hz)
        self._rate_filter = StateVariableFilter(self.filter_hz)

    def start(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:
        super().start(y0, omega, alpha_z, beta_z)
        self._y0 = y0
        self._integral = 0.0
        self._rate_filter.reset(0.0)

    def step(self, obs: Observation) -> LawStep:
        err = obs.force_ref - float(obs.force[2])
        self._integral += self.kp * err * obs.dt
        y_ref = self._y0 + self.sign * (self._integral + self.kd * err)
        # ẏ_r of eq. (12); the derivative of the (filtered) error for kd, and ÿ_r, come
        # from a state-variable filter so that noise is not differentiated raw.
        self._rate_filter.update(err, obs.dt)
        yd_ref = self.sign * (self.kp * err + self.kd * self._rate_filter.rate)
        ydd_ref = self.sign * (self.kp * self._rate_filter.rate + self.kd * self._rate_filter.accel)
        return LawStep(reference=(y_ref, yd_ref, ydd_ref), signal=err)
