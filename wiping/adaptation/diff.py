"""The Diff method, eq. (16).

A position-like force error ε is turned into an error that is already an acceleration
for the DMP's spring–damper system, i.e. eq. (6) applied to ε with the goal taken as 0
(the error is relative)::

    ε = s · kl (F0 − F)
    (16)  e = ε̈ / Ω² + αz βz ε + (αz / Ω) ε̇

with F the force along the controlled direction and ``s = −1`` (the DOF points away from
the surface, :data:`~wiping.adaptation.base.SIGN`). ε̇ and ε̈ come from a critically
damped state-variable filter of ε, which starts at the first ε at rest (ε̇ = ε̈ = 0).

The gain is given per period, as Direct's: ``kl`` (:class:`DiffGains`) is the depth, in metres,
by which a constant force error of 1 N moves the commanded path in one period. For a constant
error (16) is e = αz βz ε, one period adds G e to the forcing term and moves the DMP's steady
output by G e / (αz βz) = G ε, so the per-tick gain of (16a) is

    kl_tick = kl / G,      G = r² p̄ n_T Γ̄   (:meth:`AdaptationLaw.pass_gain`)

and the two laws have the same static effect per period at the same ``kl``.

Interpretation (``docs/method.md``): the printed eq. (16) carries a "(g − k2 y)" term;
taken literally a non-zero g would pin the force to a wrong offset, so g = 0 here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wiping.adaptation.base import SIGN, AdaptationLaw, LawStep, Mode, Observation
from wiping.adaptation.filters import StateVariableFilter
from wiping.util.validation import check_range


@dataclass(frozen=True)
class DiffGains:
    """Gains of eq. (16); also the scenario's ``gains.diff`` section.

    Attributes:
        kl: gain per period, m/(N·period), in [0, 1]: the change of the commanded depth per
            newton of constant force error and per period (module docstring). The per-tick gain
            of (16a) is kl / G (:meth:`per_tick`). The default is the robust fair gain of
            ``wiping sweep`` (half the smallest critical gain on the envelope's hard conditions;
            ``docs/method.md``).
        filter_hz: cut-off of the state-variable filter that gives ε̇ and ε̈, Hz, in (0, 100].
    """

    kl: float = 1.41e-3
    filter_hz: float = 8.0

    def __post_init__(self) -> None:
        check_range("kl", self.kl, 0.0, 1.0)
        check_range("filter_hz", self.filter_hz, 0.0, 100.0, lo_open=True)

    def per_tick(self, pass_gain: float) -> float:
        """kl_tick = kl / G, the gain of eq. (16a) in m/N."""
        return self.kl / pass_gain


class Diff(AdaptationLaw):
    """Eq. (16) on DMP DOF ``dof``."""

    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "diff"

    def __init__(self, gains: DiffGains | None = None, dof: int = 2) -> None:
        super().__init__(dof)
        self.gains = DiffGains() if gains is None else gains
        self._filter = StateVariableFilter(self.gains.filter_hz)
        self._alpha_z = 8.0
        self._beta_z = 2.0
        self._primed = False

    def reset(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:
        """Keep αz, βz; the filter starts at the first ε, at rest (:meth:`step`)."""
        self._alpha_z, self._beta_z = alpha_z, beta_z
        self._primed = False

    def step(self, obs: Observation) -> LawStep:
        """Eq. (16) for this tick. On the first tick after :meth:`reset` the filter is set to
        ε at rest (ε̇ = ε̈ = 0) before its update: started at 0 it would see a step of ε and
        differentiate it (a kick of the DMP's acceleration on the first tick)."""
        err = obs.force_ref - obs.normal_force()
        eps = SIGN * self.gains.per_tick(self.pass_gain(obs)) * err
        f = self._filter
        if not self._primed:
            f.reset(eps)
            self._primed = True
        f.update(eps, obs.dt)
        w = obs.omega
        e = f.accel / (w * w) + self._alpha_z * self._beta_z * f.value + self._alpha_z / w * f.rate
        return LawStep(error=e, signal=err)
