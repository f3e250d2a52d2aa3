"""The one interface every adaptation or coaching law implements.

A law owns one DMP degree of freedom. Once per task tick the runner hands it an
:class:`Observation` (what the sensors and the tutor show at that instant) and the
law answers with a :class:`LawStep`: either an error for the DMP's weight update
with an external error (eqs. (7)–(8) fed by eqs. (14), (16), (17)–(19)), or a new
reference trajectory sample to be learned through eqs. (6)–(9) (the
velocity-resolved baseline), plus an optional acceleration-level coupling term
(eq. 15). The runner collects the steps of all laws and applies them to the DMP
in one update, so that every kernel's P is updated exactly once per tick.

Adding a law means subclassing :class:`AdaptationLaw`; the runner does not change.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np

Mode = Literal["learn", "adapt"]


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
        tool_pos: Tool-tip position (m).
        markers: Positions of the gesture markers, shape (k, 3), or ``None``.
    """

    t: float
    dt: float
    phase: float
    omega: float
    force: np.ndarray
    force_ref: float
    tool_pos: np.ndarray
    markers: np.ndarray | None = None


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


@dataclass
class AdaptationLaw(ABC):
    """Base class: a law acting on DMP degree of freedom ``dof``.

    Subclasses set the class variable ``mode`` (the DMP learning mode the DOF is put in
    while the law is active) and implement :meth:`step`. :meth:`start` is called once
    when the law becomes active, with the DMP's current output on that DOF, so that
    laws with internal state (integrators, filters) start without a jump.
    """

    dof: int = 2
    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "law"
    _started: bool = field(default=False, init=False, repr=False)

    def start(self, y0: float, omega: float, alpha_z: float, beta_z: float) -> None:
        """Initialise internal state; ``y0`` is the DMP output on :attr:`dof`."""
        self._started = True

    @abstractmethod
    def step(self, obs: Observation) -> LawStep:
        """Compute this tick's update from the observation."""
