"""The Direct method, eq. (14), with the optional feedback term of eq. (15).

The force error itself replaces the regression error of eq. (9), the same for every
kernel of the DOF::

    (14)  e = s · kl (F0 − F)
    (15)  dz/dt = Ω ( αz (βz (g − y) − z) + f(φ) + d ),   d = s · kfb (F0 − F)

with F the force along the controlled direction and ``s = −1`` (the DOF points away from
the surface, :data:`~wiping.adaptation.base.SIGN`). The DMP integrates f twice, so the
method lags slightly; at high gain it goes unstable at a harmonic of Ω (the paper's 1-D
model: the 4th–5th at αz = 8; in this cell the growth shows at the 8th–9th, near the arm's
vertical mode in contact, ``docs/method.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wiping._validation import check_range
from wiping.adaptation.base import SIGN, AdaptationLaw, LawStep, Mode, Observation


@dataclass(frozen=True)
class DirectGains:
    """Gains of eqs. (14)–(15); also the scenario's ``gains.direct`` section.

    Attributes:
        kl: learning gain, m/N, in [0, 1]: e and d are in the units of the forcing term f,
            which are those of y (eq. (1): z = ẏ/Ω is in m). The default is the fair gain of
            ``wiping sweep`` (half the critical gain; ``docs/method.md``).
        kfb: feedback gain of eq. (15), m/N, in [0, 10] (0: no feedback term).
    """

    kl: float = 0.004
    kfb: float = 0.0

    def __post_init__(self) -> None:
        check_range("kl", self.kl, 0.0, 1.0)
        check_range("kfb", self.kfb, 0.0, 10.0)


class Direct(AdaptationLaw):
    """Eq. (14) (+ eq. (15) when ``kfb > 0``) on DMP DOF ``dof``."""

    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "direct"

    def __init__(self, gains: DirectGains | None = None, dof: int = 2) -> None:
        super().__init__(dof)
        self.gains = DirectGains() if gains is None else gains

    def step(self, obs: Observation) -> LawStep:
        err = obs.force_ref - obs.normal_force()
        g = self.gains
        return LawStep(error=SIGN * g.kl * err, coupling=SIGN * g.kfb * err, signal=err)
