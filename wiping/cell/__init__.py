"""The wiping cell: one MuJoCo scene with its F/T sensor, Cartesian impedance and mink IK, stepped
at two rates (:mod:`~wiping.cell.cell`); what defines it (:mod:`~wiping.cell.config`); and the
physics-rate part of a tick behind one interface (:mod:`~wiping.cell.loop`), in Python
(:class:`~wiping.cell.loop.PythonLoop`) and compiled (:mod:`~wiping.cell.physics_loop`)."""

from wiping.cell.cell import WipingCell
from wiping.cell.config import (
    FRAME_SITES,
    MAX_PHYSICS_HZ,
    MIN_RATE_HZ,
    SETPOINT_MODES,
    TORQUE_LAWS,
    CellConfig,
    ControlParams,
)

__all__ = [
    "FRAME_SITES",
    "MAX_PHYSICS_HZ",
    "MIN_RATE_HZ",
    "SETPOINT_MODES",
    "TORQUE_LAWS",
    "CellConfig",
    "ControlParams",
    "WipingCell",
]
