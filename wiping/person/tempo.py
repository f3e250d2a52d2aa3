"""The person's tempo: the period they demonstrate at, and a change of tempo while they lead.

A person does not tell the robot their tempo. :class:`TempoParams` (the scenario's ``tempo``
section) says what the simulated person does; the robot is told only ``task.period_s``, the
nominal period, which with ``dmp.phase_source = "afo"`` is the oscillator's first guess:

- ``demo_period_s``: the person demonstrates at this period (default: ``task.period_s``);
- ``lead_period_s``: from adaptation period ``lead_first_period`` on, for ``lead_periods``
  periods of the DMP, the person takes the tool again and leads it at this period, changing
  their frequency linearly from 2π / ``demo_period_s`` to 2π / ``lead_period_s`` over ``ramp_s``.

Leading is a new demonstration segment: as during the demonstration, the robot's x, y target is
the person's hand, so the tool goes where the person moves it (the DMP's z stays with the force
law). The person joins the robot in step: with ψ = θ_d(t_d) − Φ(t_d) the offset between the
demonstration's phase θ_d = Ω_d t and the DMP's unwrapped phase Φ at the end of the
demonstration t_d, the person's stroke phase at the start of the lead t0 is θ(t0) = Φ(t0) + ψ,
and then (:class:`PersonTempo`)::

    θ(t) = θ(t0) + Ω_d τ + (Ω_l − Ω_d) τ² / (2 R)              τ = t − t0 < R
    θ(t) = θ(t0) + Ω_d R + (Ω_l − Ω_d) R / 2 + Ω_l (τ − R)     τ >= R

(R = ``ramp_s``; the hand is the demonstration's stroke at θ(t), :meth:`Demonstration.at_phase`).
After the lead the person lets go and the robot wipes on alone. The person's instantaneous
frequency θ̇ is the *true* Ω of the metrics (``omega_true``); the robot never sees it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wiping.person.demonstration import Demonstration
from wiping.util.validation import check_int, check_range

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class TempoParams:
    """What the simulated person's tempo does; also the scenario's ``tempo`` section.

    Attributes:
        demo_period_s: period of the demonstration, s, in [0.2, 20]; ``None``: ``task.period_s``.
        lead_period_s: period at which the person leads the tool in adaptation, s, in [0.2, 20];
            ``None``: the person does not lead.
        lead_first_period: adaptation period at whose start the person takes the tool, in
            [1, 10000].
        lead_periods: DMP periods the person leads, in [1, 10000].
        ramp_s: time over which the person's frequency changes linearly to the lead's, s, in
            [0, 20].
    """

    demo_period_s: float | None = None
    lead_period_s: float | None = None
    lead_first_period: int = 1
    lead_periods: int = 6
    ramp_s: float = 0.5

    def __post_init__(self) -> None:
        if self.demo_period_s is not None:
            check_range("demo_period_s", self.demo_period_s, 0.2, 20.0)
        if self.lead_period_s is not None:
            check_range("lead_period_s", self.lead_period_s, 0.2, 20.0)
        check_int("lead_first_period", self.lead_first_period, 1, 10000)
        check_int("lead_periods", self.lead_periods, 1, 10000)
        check_range("ramp_s", self.ramp_s, 0.0, 20.0)

    @property
    def active(self) -> bool:
        """Whether the person's tempo differs from the plain set-up (a demonstration period of
        its own, or a lead)."""
        return self.demo_period_s is not None or self.lead_period_s is not None

    @property
    def leads(self) -> bool:
        """Whether the person leads the tool during adaptation."""
        return self.lead_period_s is not None

    @property
    def last_lead_period(self) -> int:
        """The last adaptation period of the lead (``lead_first_period`` + ``lead_periods`` − 1)."""
        return self.lead_first_period + self.lead_periods - 1


class PersonTempo:
    """The simulated person's stroke phase and frequency over a run (module docstring).

    Args:
        params: the scenario's ``tempo`` section.
        demo: the demonstrated stroke (at ``demo_period_s``).
    """

    def __init__(self, params: TempoParams, demo: Demonstration) -> None:
        self.params = params
        self.demo = demo
        self.demo_omega = demo.omega
        lead = params.lead_period_s
        self.lead_omega = self.demo_omega if lead is None else TWO_PI / lead
        self.offset = 0.0
        """ψ = θ_d − Φ at the end of the demonstration, rad."""
        self.lead_start: float | None = None
        """t0, the run time at which the person took the tool (s), once they have."""
        self._theta0 = 0.0

    def leads(self, period: int) -> bool:
        """Whether the person leads the tool in adaptation period ``period``."""
        p = self.params
        return p.leads and p.lead_first_period <= period <= p.last_lead_period

    def end_demonstration(self, t: float, robot_phase: float) -> None:
        """Keep ψ = Ω_d t − Φ: how the demonstration's phase leads the DMP's at its end.

        Args:
            t: the run time just after the demonstration, s.
            robot_phase: the DMP's unwrapped phase Φ then, rad.
        """
        self.offset = self.demo_omega * t - robot_phase

    def _phase(self, tau: float) -> tuple[float, float, float]:
        """θ − θ(t0), θ̇ and θ̈ at τ = t − t0 >= 0 (the module docstring's ramp)."""
        wd, wl, ramp = self.demo_omega, self.lead_omega, self.params.ramp_s
        if tau < ramp:
            accel = (wl - wd) / ramp
            return wd * tau + accel * tau * tau / 2, wd + accel * tau, accel
        return wd * ramp + (wl - wd) * ramp / 2 + wl * (tau - ramp), wl, 0.0

    def hand(self, t: float, robot_phase: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The leading hand's position, velocity and acceleration at run time ``t``.

        The first call starts the lead: the person joins at θ(t0) = Φ(t0) + ψ.

        Args:
            t: the run time, s.
            robot_phase: the DMP's unwrapped phase Φ at ``t`` (read at the first call only).

        Returns:
            Position, velocity, acceleration, each shape (3,), z = 0.
        """
        if self.lead_start is None:
            self.lead_start = t
            self._theta0 = robot_phase + self.offset
        dtheta, rate, accel = self._phase(t - self.lead_start)
        return self.demo.at_phase(self._theta0 + dtheta, rate, accel)

    def omega_true(self, t: float) -> float:
        """The person's frequency θ̇ at run time ``t`` (rad/s): Ω_d until they take the tool,
        then the ramp to Ω_l, which they keep after letting go."""
        if self.lead_start is None or t < self.lead_start:
            return self.demo_omega
        return self._phase(t - self.lead_start)[1]
