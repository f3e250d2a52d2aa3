"""The Direct method, eq. (14), with the optional feedback term of eq. (15).

The force error itself replaces the regression error of eq. (9), the same for every
kernel of the DOF::

    (14)  e = s · kl (F0 − F)
    (15)  dz/dt = Ω ( αz (βz (g − y) − z) + f(φ) + d ),   d = s · kfb (F0 − F)

with F the force along the controlled direction and ``s = −1`` (the DOF points away from
the surface, :data:`~wiping.adaptation.base.SIGN`).

The gain is given per period: ``kl`` (:class:`DirectGains`) is the depth, in metres, by which a
constant force error of 1 N moves the commanded path in one period. The per-tick gain of (14) is

    kl_tick = kl · αz βz / G,      G = r² p̄ n_T Γ̄   (:meth:`AdaptationLaw.pass_gain`)

since one period of a constant e adds G e to the forcing term, which moves the DMP's steady
output by G e / (αz βz). The DMP integrates f twice, so the
method lags slightly; at high gain it goes unstable at a harmonic of Ω (the paper's 1-D
model: the 4th–5th at αz = 8; in this cell the growth shows at the 8th–9th, near the arm's
vertical mode in contact, ``docs/method.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wiping.adaptation.base import SIGN, AdaptationLaw, LawStep, Mode, Observation
from wiping.util.validation import check_range


@dataclass(frozen=True)
class DirectGains:
    """Gains of eqs. (14)–(15); also the scenario's ``gains.direct`` section.

    Attributes:
        kl: learning gain per period, m/(N·period), in [0, 1]: the change of the commanded depth
            per newton of constant force error and per period (module docstring), whatever the
            period, the task rate, the kernels or the floor on P. The per-tick gain of (14) is
            kl · αz βz / G (:meth:`per_tick`). The default is the robust fair gain of
            ``wiping sweep`` (half the smallest critical gain on the envelope's hard conditions;
            ``docs/method.md``).
        kfb: feedback gain of eq. (15), m/N, in [0, 10] (0: no feedback term). d acts at every
            tick and is not accumulated, so kfb does not depend on the period, the task rate or
            the kernels; its steady effect on the path is kfb / (αz βz) metres per newton.
    """

    kl: float = 1.6e-4
    kfb: float = 0.0

    def __post_init__(self) -> None:
        check_range("kl", self.kl, 0.0, 1.0)
        check_range("kfb", self.kfb, 0.0, 10.0)

    def per_tick(self, pass_gain: float, stiffness: float) -> float:
        """kl_tick = kl · αz βz / G, the gain of eq. (14) in m/N (e in forcing units), from G
        and ``stiffness`` = αz βz."""
        return self.kl * stiffness / pass_gain


class Direct(AdaptationLaw):
    """Eq. (14) (+ eq. (15) when ``kfb > 0``) on DMP DOF ``dof``."""

    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "direct"

    def __init__(self, gains: DirectGains | None = None, dof: int = 2) -> None:
        super().__init__(dof)
        self.gains = DirectGains() if gains is None else gains
        self._stiffness = 16.0  # αz βz, from reset()

    def reset(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:
        self._stiffness = alpha_z * beta_z

    def step(self, obs: Observation) -> LawStep:
        err = obs.force_ref - obs.normal_force()
        g = self.gains
        kl = g.per_tick(self.pass_gain(obs), self._stiffness)
        return LawStep(error=SIGN * kl * err, coupling=SIGN * g.kfb * err, signal=err)
