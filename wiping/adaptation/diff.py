"""The Diff method, eq. (16).

A position-like force error ε is turned into an error that is already an acceleration
for the DMP's spring–damper system, i.e. eq. (6) applied to ε with the goal taken as 0
(the error is relative)::

    ε = s · kl (F0 − F)
    (16)  e = ε̈ / Ω² + αz βz ε + (αz / Ω) ε̇

``s = −1`` for a z axis pointing up (too little force drives the tool down). ε̇ and ε̈
come from a critically damped state-variable filter of ε.

Interpretation (see ``PAPER.md``): the printed eq. (16) carries a "(g − k2 y)" term;
taken literally a non-zero g would pin the force to a wrong offset, so g = 0 here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from wiping._validation import check_nonnegative, check_positive
from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation
from wiping.adaptation.filters import StateVariableFilter


@dataclass
class Diff(AdaptationLaw):
    """Eq. (16). ``kl`` in m/N; ``filter_hz`` is the cutoff of the ε filter."""

    kl: float = 0.0362
    sign: float = -1.0
    filter_hz: float = 8.0
    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "diff"
    _filter: StateVariableFilter = field(init=False, repr=False)
    _alpha_z: float = field(default=8.0, init=False, repr=False)
    _beta_z: float = field(default=2.0, init=False, repr=False)

    def __post_init__(self) -> None:
        check_nonnegative("kl", self.kl)
        check_positive("filter_hz", self.filter_hz)
        self._filter = StateVariableFilter(self.filter_hz)

    def start(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:
        super().start(y0, omega, alpha_z, beta_z)
        self._alpha_z, self._beta_z = alpha_z, beta_z
        self._filter.reset(0.0)

    def step(self, obs: Observation) -> LawStep:
        err = obs.force_ref - float(obs.force[2])
        eps = self.sign * self.kl * err
        f = self._filter
        f.update(eps, obs.dt)
        w = obs.omega
        e = f.accel / (w * w) + self._alpha_z * self._beta_z * f.value + self._alpha_z / w * f.rate
        return LawStep(error=e, signal=err)
