"""The physics-rate part of a task tick behind one small interface: :class:`TickLoop`.

A cell's task tick is the IK and the setpoint (:meth:`WipingCell.step_task
<wiping.cell.WipingCell.step_task>`), then a :class:`TickLoop`: the impedance reference, the
physics steps with the torque law and an F/T sample each, the F/T processing. Two implement it,
side by side, on the same memory (the tick's :class:`~wiping.control.workspace.Workspace`):

* :class:`PythonLoop`, the reference: the impedance's and the sensor's own methods, one call
  each, and the watch of the joints' speeds and the torques (:mod:`wiping.cell.monitor`); the
  only one for the exact torque law (``control.torque_law = "exact"``) and the pseudo-inverse
  projector;
* :class:`~wiping.cell.physics_loop.PhysicsLoop`, the same tick compiled (the same numbers to
  rounding, about 1.5 times faster per tick).

:func:`make_loop` chooses, as a cell's ``physics_loop`` argument or else ``WIPING_PHYSICS_LOOP``
says: ``"python"``, ``"compiled"`` (an error if it cannot be used) or ``"auto"`` (the default:
the compiled loop where it can be used — the extension is built, ``libmujoco`` is found, the torque
law is the linearised one, the projector the dynamic one, the buffers are gathered by index and
MuJoCo clamps ``ctrl`` itself; the error says which is missing).
"""

from __future__ import annotations

import logging
import math
import os
from typing import Protocol

import mujoco
import numpy as np

from wiping.cell.monitor import watch_steps
from wiping.cell.physics_loop import compiled_loop
from wiping.control.impedance import CartesianImpedance
from wiping.control.sensor import FTSensor
from wiping.control.setpoint import SetpointPair
from wiping.errors import ConfigError

_log = logging.getLogger(__name__)

ENV = "WIPING_PHYSICS_LOOP"
CHOICES: tuple[str, ...] = ("auto", "compiled", "python")


class TickLoop(Protocol):
    """What a cell's tick runs after its IK and setpoint (module docstring)."""

    steps: int
    """Physics steps per tick."""
    refreshes_kinematics: bool
    """Whether a tick ends with the kinematics of the new state computed."""

    def run(self, dynamics: bool) -> bool:
        """One tick (refreshing ``Λ``, ``D`` and the nullspace terms first if ``dynamics``),
        each physics step's row of the workspace's ``watch`` written (:mod:`wiping.cell.monitor`);
        whether the cell's stability check must run."""
        ...


class PythonLoop:
    """The tick with the impedance's and the sensor's Python methods (module docstring).

    Args:
        model: the cell's model.
        data: the cell's data.
        impedance: the cell's impedance controller.
        sensor: the cell's F/T sensor.
        setpoints: the cell's setpoint pair.
        steps: physics steps per tick.
        interpolate: ``control.setpoint_mode == "interpolate"``.
        linearized: ``control.torque_law == "linearized"`` (else the exact law at every step).
    """

    refreshes_kinematics = False

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        impedance: CartesianImpedance,
        sensor: FTSensor,
        setpoints: SetpointPair,
        steps: int,
        interpolate: bool = True,
        linearized: bool = True,
    ) -> None:
        self.steps = steps
        self._model, self._data = model, data
        self._impedance, self._sensor, self._setpoints = impedance, sensor, setpoints
        self._interpolate, self._linearized = interpolate, linearized
        ws, n = impedance.workspace, impedance.n
        self._watched = (data.qvel[:n], data.ctrl)  # after each step: the arm's q̇, the torques
        self._rows = (np.zeros((steps, n)), np.zeros((steps, n)))
        self._limits = (ws["qd_max_inv"], ws["ctrl_range"])
        self._watch = ws["watch"] if ws.dims.steps == steps else np.zeros((steps, 3))

    def run(self, dynamics: bool) -> bool:
        """The tick of :mod:`wiping.cell.physics_loop`'s docstring, step by step; always asks for
        the stability check."""
        m, d, steps = self._model, self._data, self.steps
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        imp = self._impedance
        record = self._sensor.record
        imp.reference.set_tick(self._setpoints, steps, self._interpolate)
        step1(m, d)
        if dynamics:
            imp.update_dynamics()
        if self._linearized:
            imp.linearize(steps)
            compute = imp.compute_linearized
        else:
            compute = imp.compute
        qvel, ctrl = self._watched
        qvel_rows, ctrl_rows = self._rows
        compute()
        step2(m, d)
        record(0)
        qvel_rows[0] = qvel
        ctrl_rows[0] = ctrl
        for i in range(1, steps):
            step1(m, d)
            compute()
            step2(m, d)
            record(i)
            qvel_rows[i] = qvel
            ctrl_rows[i] = ctrl
        self._sensor.process(steps)
        watch_steps(qvel_rows, ctrl_rows, *self._limits, self._watch)
        return True


def choice(wanted: str | None = None) -> str:
    """``wanted`` if given, else the loop asked for by :data:`ENV` (``"auto"`` when unset).

    Raises:
        ConfigError: ``wanted`` or the variable is not one of :data:`CHOICES`.
    """
    if wanted is not None:
        if wanted not in CHOICES:
            raise ConfigError(f"physics_loop must be one of {', '.join(CHOICES)}, got {wanted!r}")
        return wanted
    value = os.environ.get(ENV, "auto").strip().lower() or "auto"
    if value not in CHOICES:
        raise ConfigError(f"{ENV} must be one of {', '.join(CHOICES)}, got {value!r}")
    return value


def make_loop(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    impedance: CartesianImpedance,
    sensor: FTSensor,
    setpoints: SetpointPair,
    steps: int,
    *,
    interpolate: bool = True,
    linearized: bool = True,
    force_limit_n: float = math.inf,
    wanted: str | None = None,
) -> TickLoop:
    """The cell's tick loop, as ``wanted`` (one of :data:`CHOICES`; by default as :data:`ENV`
    says; module docstring).

    Raises:
        ConfigError: ``wanted`` or :data:`ENV` is not a choice, or it is ``"compiled"`` and the
            compiled loop cannot be used (the message says why).
    """
    wanted = choice(wanted)
    if wanted != "python":
        if linearized:
            loop, reason = compiled_loop(
                model, data, impedance, sensor, setpoints, steps, interpolate, force_limit_n
            )
            if loop is not None:
                return loop
        else:
            reason = 'it runs the "linearized" torque law, not "exact"'
        if wanted == "compiled":
            raise ConfigError(f"the compiled physics loop cannot be used: {reason}")
        if linearized:
            _log.info("the Python physics loop runs: %s", reason)
    return PythonLoop(model, data, impedance, sensor, setpoints, steps, interpolate, linearized)


__all__ = ["CHOICES", "ENV", "PythonLoop", "TickLoop", "choice", "make_loop"]
