"""The one interface every adaptation or coaching law implements.

A law owns one DMP degree of freedom. When adaptation starts the law takes the DMP over on that DOF
(:meth:`AdaptationLaw.start`: the DOF's learning mode, its covariance row at the periodic steady
state p̄ that the gains per period assume, and the law's own state from the DMP's αz, βz, Ω and
output; a filter of the law starts at its first input, :meth:`AdaptationLaw.step`). Then, once per
task tick, the runner hands it an :class:`Observation` (what the sensors and the tutor show at that
instant) and the law answers with a :class:`LawStep`: either an error for the DMP's weight update
with an external error (eqs. (7)–(8) fed by eqs. (14), (16), (17)–(19)), or a new reference
trajectory sample to be learned through eqs. (6)–(9) (the velocity-resolved baseline), plus an
optional acceleration-level coupling term (eq. 15). The runner collects the steps of all laws into
one :class:`~wiping.dmp.primitive.DMPUpdate`, which the DMP applies in one update, so that every
kernel's P is updated exactly once per tick.

Force laws control the force along an explicit unit vector, :attr:`Observation.direction`
(world z, or the estimated surface normal), and move their DOF along it: the DOF's positive sense
points away from the surface, so too little force must lower it, ``e = −k (F0 − F)`` with
``F = force · direction``.

Adding a law means subclassing :class:`AdaptationLaw`; the runner does not change.

Gains per period. A law in mode "adapt" feeds an error into eq. (7) at every tick, so what a
per-tick gain does over a stroke depends on the number of ticks per period, the kernels and the
floor on P. :meth:`AdaptationLaw.pass_gain` gives the DMP's gain per period G
(:func:`wiping.dmp.rls.pass_gain`) for the Ω and dt of an observation; the force laws state their
gains per period and divide by it (``docs/method.md``, section 9).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar, Literal

import numpy as np

from wiping.dmp.params import DMPParams
from wiping.dmp.rls import pass_gain
from wiping.util.validation import check_int

if TYPE_CHECKING:
    from wiping.dmp.primitive import PeriodicDMP

Mode = Literal["learn", "adapt"]
SIGN = -1.0
"""The sign of every force law: the adapted DOF points away from the surface (module docstring)."""


@dataclass
class Observation:
    """Measurements available to a law at one task tick (all in the world frame, SI units).

    Attributes:
        t: Time since the start of the run (s).
        dt: Task-layer time step (s).
        phase: DMP phase φ (rad, wrapped to [0, 2π)).
        omega: DMP frequency Ω (rad/s).
        force: Contact force the environment exerts on the tool, as measured by the
            F/T sensor after tare and filtering (N). Pressing down on a table gives
            ``force[2] > 0``.
        force_ref: Desired contact force F0(φ) (N), positive = pressing.
        direction: Unit vector along which the force is controlled (out of the surface): world
            z, or the estimated surface normal (:mod:`wiping.adaptation.normal`).
        tool_pos: Tool-tip position (m).
        markers: Positions of the gesture markers, shape (k, 3), or ``None``; a row of NaN is
            a marker the camera's tracker has lost.
        in_contact: Whether the normal estimate saw the pad pressing at this tick (always true
            when the normal is world z).
    """

    t: float
    dt: float
    phase: float
    omega: float
    force: np.ndarray
    force_ref: float
    tool_pos: np.ndarray
    direction: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    markers: np.ndarray | None = None
    in_contact: bool = True

    def normal_force(self) -> float:
        """The measured force along :attr:`direction`, N."""
        return float(np.dot(self.force, self.direction))


@dataclass
class LawStep:
    """A law's answer for one tick.

    Attributes:
        error: External error e for eqs. (7)–(8) (used when the law's mode is ``"adapt"``).
        reference: ``(y_ref, ẏ_ref, ÿ_ref)`` to learn through eqs. (6)–(9) (mode ``"learn"``).
        coupling: Acceleration coupling d added inside eq. (1) (eq. 15); 0 for none.
        signal: The law's error signal for logging and plots (its unit depends on the law).
    """

    error: float = 0.0
    reference: tuple[float, float, float] | None = None
    coupling: float = 0.0
    signal: float = 0.0


class AdaptationLaw(ABC):
    """Base class: a law acting on DMP degree of freedom ``dof``.

    Subclasses set the class variables ``mode`` (the DMP learning mode the DOF is put in while the
    law is active) and ``name``, and implement :meth:`step`; laws with internal state
    (integrators, filters) override :meth:`reset`, which :meth:`start` calls so that they start
    without a jump.
    """

    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "law"

    def __init__(self, dof: int) -> None:
        self.dof = check_int("dof", dof, 0)
        self._dmp_config: tuple[DMPParams, float] = (DMPParams(), 1.0)
        self._gains: dict[int, float] = {}

    def start(self, dmp: PeriodicDMP) -> None:
        """Take the DMP over on :attr:`dof`: put it in :attr:`mode`, then :meth:`reset` from the
        DMP's output, Ω, αz and βz. The DMP's parameters and amplitude r are kept for
        :meth:`pass_gain`.

        The covariance every kernel of the DOF restarts from depends on the mode:

        - "adapt" (an error drives the weights, eq. (14)): P at its periodic steady state p̄
          (:meth:`~wiping.dmp.primitive.PeriodicDMP.steady_covariance`, the p̄ of
          :meth:`pass_gain`). The per-period gains divide by G = r² p̄ n_T Γ̄, which a fresh
          P = 1 would exceed by 1/p̄ = 20× in the first pass (``docs/method.md``, §10).
        - "learn" (the DMP learns a reference the law builds, eqs. (6)–(9)): a fresh
          Pi(0) = ``p_init``, as when the demonstration was learned. Such a law has no gain
          per period; a DMP that learns its reference at p̄ follows it 1/p̄ times slower (on
          ``flat_acquire`` the velocity-resolved law's mean force from period 5 is then off
          by 0.50 N instead of 0.09 N)."""
        p0 = dmp.steady_covariance() if self.mode == "adapt" else None
        dmp.restart_learning([self.dof], self.mode, p0)
        p = dmp.params
        self._dmp_config = (p, dmp.amplitude)
        self._gains = {}
        self.reset(float(dmp.y[self.dof]), dmp.omega, p.alpha_z, p.beta)

    def pass_gain(self, obs: Observation) -> float:
        """G = r² p̄ n_T Γ̄ of the DMP this law drives, with n_T = 2π / (Ω dt) from ``obs``.

        The share of a constant error e that a weight (and the forcing term) takes up in one
        period (:func:`wiping.dmp.rls.pass_gain`), which depends on n_T only through its whole
        ticks: cached per whole n_T until the next :meth:`start` (the tempo governor changes Ω
        of the observation every tick it slows, over a few hundred whole n_T). Before
        :meth:`start` the DMP is taken to have the default :class:`~wiping.dmp.params.DMPParams`.
        """
        n_t = max(round(2.0 * math.pi / (obs.omega * obs.dt)), 1)
        gain = self._gains.get(n_t)
        if gain is None:
            p, r = self._dmp_config
            gain = pass_gain(p.width, n_t, p.forgetting, p.p_min, p.p_ceiling, r)
            self._gains[n_t] = gain
        return gain

    def reset(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:  # noqa: B027
        """Initialise internal state; ``y0`` is the DMP output on :attr:`dof` (no state here)."""

    @abstractmethod
    def step(self, obs: Observation) -> LawStep:
        """Compute this tick's update from the observation."""
