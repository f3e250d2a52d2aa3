"""Learning the tool's tilt: the orientation DOFs of the periodic DMP follow the sensed normal.

The DMP carries, besides x, y and the normal offset, the two components of the tilt r = (r_x, r_y)
of eq. (23) (:mod:`wiping.adaptation.normal`) as DOFs 3 and 4, with the same phase and kernels.
While the pad presses, each is in mode "learn" and learns, through eqs. (6)–(9), the reference
built from the estimated normal n̂ = :attr:`Observation.direction`::

    r_k            = component k of eq. (23) for n̂
    r̄_k           ← r̄_k + clip(r_k − r̄_k, ±ρ dt)           rate limit ρ = ``max_tilt_rate_deg_s``
    x_f, ẋ_f, ẍ_f  = state-variable filter of r̄_k (critically damped, ``reference_hz``)
    y_ref = x_f + τ ẋ_f + τ²/2 ẍ_f,   ẏ_ref = ẋ_f + τ ẍ_f,   ÿ_ref = ẍ_f             (24)

The rate limit keeps the first discovery of a tilt (a step of up to 25° when the pad first
touches a slope) from asking the wrist for a turn it cannot make: the filter alone would turn a
20° step into a 10 Hz transient of several rad/s and the tool's inertia into newtons on the
sensor. Once the profile is learned the reference is periodic and, for the tables of the
scenarios, slower than ρ almost everywhere. The DMP's learning averages the noisy estimate over
neighbouring kernels and over periods without a delay of its own (a learned DOF reproduces its
reference as a function of phase), so the learned tilt repeats every period. τ (``lead_s``) is
the estimate's delay behind the surface (:func:`~wiping.adaptation.normal.estimate_delay`): the
reference is predicted ahead by it (a second-order Taylor step on the filter's outputs), so that
the profile the DMP learns at phase φ is the normal at φ, not the one τ earlier. The prediction
amplifies the estimate's noise, but in the learning target, which the DMP averages, not in the
commanded tilt.

When the pad loses contact (:attr:`Observation.in_contact` false: the estimate is held) the DOF
goes to mode "repeat" — the DMP keeps playing the profile it learned — and back to "learn" once
contact has been back for three times the estimate's and the filter's delays (``resume_s``,
0.29 s at the defaults): the held estimate then has caught up with the normal under the pad,
and the catch-up is not learned into the profile. The filter keeps running throughout.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar

from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation
from wiping.adaptation.filters import StateVariableFilter
from wiping.adaptation.normal import OrientationParams, estimate_delay, tilt_from_normal
from wiping.util.validation import check_int, check_range

if TYPE_CHECKING:
    from wiping.dmp.primitive import PeriodicDMP


MAX_LEAD_S = 1.0
"""The longest lead τ of eq. (24), s: a prediction further ahead than that of a 0.5 Hz stroke's
quarter period does more harm than good."""


class TiltLearning(AdaptationLaw):
    """Eq. (24) for tilt component ``component`` (0: r_x, 1: r_y) on DMP DOF ``dof``.

    Args:
        params: the ``orientation`` settings (``reference_hz``, ``max_tilt_rate_deg_s``).
        component: 0 for r_x, 1 for r_y.
        dof: the DMP DOF it learns.
        lead_s: τ of eq. (24), s, in [0, 1] (0: no prediction).
    """

    mode: ClassVar[Mode] = "learn"
    name: ClassVar[str] = "tilt"

    def __init__(
        self, params: OrientationParams, component: int, dof: int, lead_s: float = 0.0
    ) -> None:
        super().__init__(dof)
        self.lead_s = check_range("lead_s", lead_s, 0.0, MAX_LEAD_S)
        self.component = check_int("component", component, 0, 1)
        self._filter = StateVariableFilter(params.reference_hz)
        self._rate = math.radians(params.max_tilt_rate_deg_s)
        self._limited = 0.0
        self.resume_s = 3.0 * estimate_delay(params, None)
        """How long contact must be back before learning resumes, s."""
        self._back = 0.0
        self._dmp: PeriodicDMP | None = None
        self._learning = True

    def start(self, dmp: PeriodicDMP) -> None:
        """Take DOF :attr:`dof` over in mode "learn" (fresh P) and keep the DMP, whose mode this
        law switches to "repeat" while contact is lost."""
        super().start(dmp)
        self._dmp = dmp

    def reset(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:
        """Start the rate limit and the filter at rest at the DMP's tilt ``y0``."""
        self._filter.reset(y0)
        self._limited = y0
        self._learning = True
        self._back = self.resume_s

    def step(self, obs: Observation) -> LawStep:
        r = tilt_from_normal(obs.direction)[self.component]
        step = self._rate * obs.dt
        self._limited += min(max(r - self._limited, -step), step)
        f = self._filter
        f.update(self._limited, obs.dt)
        self._back = self._back + obs.dt if obs.in_contact else 0.0
        learn = self._back >= self.resume_s
        if learn != self._learning and self._dmp is not None:
            self._dmp.set_mode(self.dof, "learn" if learn else "repeat")
            self._learning = learn
        tau = self.lead_s
        y = f.value + tau * f.rate + 0.5 * tau * tau * f.accel
        return LawStep(reference=(y, f.rate + tau * f.accel, f.accel), signal=r)
