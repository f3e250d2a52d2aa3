"""Force-adaptation laws on the DOF along the surface normal.

Velocity-resolved, eqs. (10)–(13); Direct, eqs. (14)–(15); Diff, eq. (16); and for
surface-normal following the normal estimate, eqs. (20)–(23) (:mod:`~wiping.adaptation.normal`),
and the law of the tilt DOFs, eq. (24) (:mod:`~wiping.adaptation.tilt`).

Each law is a small object with the one interface of :class:`AdaptationLaw`, configured by a
frozen gains dataclass (the scenario's ``gains.<law>`` section); coaching laws
(:mod:`wiping.coaching`) share the interface.
"""

from wiping.adaptation.base import SIGN, AdaptationLaw, LawStep, Observation
from wiping.adaptation.diff import Diff, DiffGains
from wiping.adaptation.direct import Direct, DirectGains
from wiping.adaptation.filters import StateVariableFilter
from wiping.adaptation.normal import NormalEstimator, OrientationParams
from wiping.adaptation.tilt import TiltLearning
from wiping.adaptation.velocity_resolved import VelocityResolved, VelocityResolvedGains

__all__ = [
    "SIGN",
    "AdaptationLaw",
    "Diff",
    "DiffGains",
    "Direct",
    "DirectGains",
    "LawStep",
    "NormalEstimator",
    "Observation",
    "OrientationParams",
    "StateVariableFilter",
    "TiltLearning",
    "VelocityResolved",
    "VelocityResolvedGains",
]
