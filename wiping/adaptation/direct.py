"""The Direct method, eq. (14), with the optional feedback term of eq. (15).

The force error itself replaces the regression error of eq. (9), the same for every
kernel of the DOF::

    (14)  e = s · kl (F0 − F)
    (15)  dz/dt = Ω ( αz (βz (g − y) − z) + f(φ) + d ),   d = s · kfb (F0 − F)

``s = −1`` for a z axis pointing up out of the table. The DMP integrates f twice, so the
method lags slightly; at high gain it can go unstable at the 4th–5th harmonic of Ω
when αz = 8.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wiping._validation import check_nonnegative
from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation


@dataclass
class Direct(AdaptationLaw):
    """Eq. (14) (+ eq. (15) when ``kfb > 0``). ``kl`` and ``kfb`` in m/N: e and d are in the
    units of the forcing term f, which are those of y (eq. (1): z = ẏ/Ω is in m)."""

    kl: float = 0.004
    kfb: float = 0.0
    sign: float = -1.0
    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "direct"

    def __post_init__(self) -> None:
        check_nonnegative("kl", self.kl)
        check_nonnegative("kfb", self.kfb)

    def step(self, obs: Observation) -> LawStep:
        err = obs.force_ref - float(obs.force[2])
        return LawStep(
            error=self.sign * self.kl * err,
            coupling=self.sign * self.kfb * err,
            signal=err,
        )
