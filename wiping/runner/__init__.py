"""Run a scenario: the closed loop from sensor to DMP weights to target to torque.

Data flow of one task tick (``control.task_hz``, default 250 Hz), in this order
(:mod:`wiping.runner.loop`)::

    cell sensors ──► Observation ──► laws (normal DOF: force law; x, y: coaching) ─► DMP update
    (F/T, pose, camera)              eqs. (10)–(19)                                eqs. (6)–(9)
        ▲                                                                              │
        │                                                                              ▼
    physics + impedance (1 kHz) ◄── IK (mink) ◄── target y, ẏ ◄── DMP step, eqs. (1)–(5)

The package, in the order a run uses it: :mod:`~wiping.runner.assembly` builds the parts from the
scenario, :mod:`~wiping.runner.stages` runs the stages (settle, warm-up or demonstration,
adaptation), :mod:`~wiping.runner.loop` is one tick, :mod:`~wiping.runner.result` the recorded
series; :mod:`~wiping.runner.dirt` the dirt the pad wipes off, and :mod:`~wiping.runner.run` one
whole
run (:func:`simulate`). Nothing here computes a metric: :mod:`wiping.analysis` reads the finished
run, and :func:`wiping.app.experiment.run_method` does both.
"""

from __future__ import annotations

from typing import Any

from wiping.runner.assembly import Parts, assemble
from wiping.runner.loop import ClosedLoop, OnTick
from wiping.runner.result import SERIES_1D, SERIES_3D, RunResult, Series
from wiping.runner.run import (
    JOINT_SPEED_LIMIT,
    NUMERIC_ERRORS,
    coached,
    numeric_errors_raised,
    simulate,
)
from wiping.runner.stages import Progress


def __getattr__(name: str) -> Any:
    """``run_method``, which moved to :mod:`wiping.app.experiment` in 0.2 (this name goes in
    0.3): a forwarding name with a :class:`DeprecationWarning`."""
    if name == "run_method":
        import warnings

        warnings.warn(
            "wiping.runner.run_method moved to wiping.app.experiment.run_method (also "
            "wiping.run_method); the old name goes in 0.3",
            DeprecationWarning,
            stacklevel=2,
        )
        from wiping.app.experiment import run_method

        return run_method
    raise AttributeError(f"module 'wiping.runner' has no attribute {name!r}")


__all__ = [
    "JOINT_SPEED_LIMIT",
    "NUMERIC_ERRORS",
    "SERIES_1D",
    "SERIES_3D",
    "ClosedLoop",
    "OnTick",
    "Parts",
    "Progress",
    "RunResult",
    "Series",
    "assemble",
    "coached",
    "numeric_errors_raised",
    "simulate",
]
