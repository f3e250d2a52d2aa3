"""Force-adaptation laws on the surface-normal DOF.

Velocity-resolved, eqs. (10)–(13); Direct, eqs. (14)–(15); Diff, eq. (16).

Each law is a small object with the one interface of :class:`AdaptationLaw`; coaching
laws (:mod:`wiping.coaching`) share it.
"""

from wiping.adaptation.base import AdaptationLaw, LawStep, Observation
from wiping.adaptation.diff import Diff
from wiping.adaptation.direct import Direct
from wiping.adaptation.filters import StateVariableFilter
from wiping.adaptation.velocity_resolved import VelocityResolved

__all__ = [
    "AdaptationLaw",
    "Diff",
    "Direct",
    "LawStep",
    "Observation",
    "StateVariableFilter",
    "VelocityResolved",
]
