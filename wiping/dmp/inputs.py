"""Per-DOF vectors handed to the DMP's hot path (an error e, a coupling d), checked without
allocating; the phase-rate scale of a step (:func:`check_rate`)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wiping.errors import ConfigError
from wiping.util.validation import check_vector

FloatArray = NDArray[np.float64]
_F64 = np.dtype(np.float64)


class DofVectors:
    """Checks vectors of one number per DOF: the right length and finite.

    A float64 ndarray of shape (n_dofs,) passes as it is (no copy): one dot product into a
    preallocated 0-d scratch tells whether it is finite. Anything else goes through
    :func:`~wiping.util.validation.check_vector` (a new array, or a one-line ConfigError).

    Args:
        n_dofs: the number of DOFs.
    """

    def __init__(self, n_dofs: int) -> None:
        self._n = n_dofs
        self._shape = (n_dofs,)
        self._s0 = np.zeros(())  # 0-d scratch for the dot product

    def check(self, name: str, value: ArrayLike) -> FloatArray:
        """``value`` as a finite vector of n_dofs (no copy for an ndarray of that shape).

        Raises:
            ConfigError: ``"<name> must have <n> elements, got ..."`` or ``"<name> must be
                finite, got [...]"``.
        """
        if type(value) is np.ndarray and value.shape == self._shape and value.dtype is _F64:
            value.dot(value, out=self._s0)  # finite unless NaN/inf (or overflow)
            if math.isfinite(self._s0):
                return value
        return check_vector(name, value, self._n)


def check_rate(rate: float, signal: float | None) -> float:
    """The phase-rate scale s of :meth:`~wiping.dmp.primitive.PeriodicDMP.step` (and ``update``),
    checked: in (0, 1], and 1 when the phase source follows a ``signal``."""
    if not 0.0 < rate <= 1.0:
        raise ConfigError(f"rate must be in (0, 1], got {rate!r}")
    if signal is not None:
        raise ConfigError("rate must be 1 when the phase source follows a signal")
    return rate


def n_dofs_of(goal: ArrayLike) -> int:
    """The number of DOFs of a DMP: the length of its goal vector (ConfigError if it is none)."""
    goal_arr = np.asarray(goal, dtype=float).reshape(-1) if np.ndim(goal) <= 1 else None
    if goal_arr is None or goal_arr.size < 1:
        raise ConfigError(f"goal must be a vector of at least one number, got {goal!r}")
    return int(goal_arr.size)
