"""Von Mises kernels of the periodic DMP, eqs. (3)–(4).

::

    (4)  Γi(φ) = exp( hi (cos(φ − ci) − 1) ),   ci = 2π (i − 1) / N,  i = 1..N
    (3)  f(φ)  = r · Σi Γi(φ) wi / Σi Γi(φ)

The hot path evaluates (4) without trigonometric calls per kernel: with the angle-addition
identity cos(φ − ci) = cos φ cos ci + sin φ sin ci, the exponent is one small matrix product
``[cos φ, sin φ, 1] @ [[h cos ci], [h sin ci], [−h]]`` followed by one in-place ``exp``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def kernel_centres(n_kernels: int) -> FloatArray:
    """ci = 2π (i − 1)/N, i = 1..N: N centres equally spaced on [0, 2π)."""
    return 2.0 * math.pi * np.arange(n_kernels, dtype=float) / n_kernels


def activations(phase: ArrayLike, n_kernels: int, width: float) -> FloatArray:
    """Γ(φ) of eq. (4) for one phase (shape (N,)) or many phases (shape (K, N)).

    This is the reference (allocating) form; :class:`KernelBank` is the allocation-free one.
    """
    c = kernel_centres(n_kernels)
    phi = np.asarray(phase, dtype=float)
    return np.asarray(np.exp(width * (np.cos(phi[..., None] - c) - 1.0)))


def forcing_from(gamma: FloatArray, weights: FloatArray, r: float) -> FloatArray:
    """f = r Σ Γi wi / Σ Γi of eq. (3); ``gamma`` (..., N), ``weights`` (n_dofs, N)."""
    g = np.asarray(gamma, dtype=float)
    return np.asarray(r * (g @ np.asarray(weights).T) / g.sum(axis=-1, keepdims=True))


class KernelBank:
    """Allocation-free evaluation of Γ(φ), eq. (4), at one phase at a time.

    ``evaluate(phase)`` writes into :attr:`gamma` (shape (N,)) and caches on the phase
    value: a second call at the same φ costs nothing.
    """

    def __init__(self, n_kernels: int, width: float) -> None:
        self.n_kernels = n_kernels
        self.width = width
        c = kernel_centres(n_kernels)
        # rows: h cos ci, h sin ci, −h ; exponent = [cos φ, sin φ, 1] @ coef
        self._coef = np.ascontiguousarray(
            np.vstack([width * np.cos(c), width * np.sin(c), np.full(n_kernels, -width)])
        )
        self._trig = np.zeros(3)
        self._trig[2] = 1.0
        self.gamma = np.zeros(n_kernels)
        self.gamma_row = self.gamma.reshape(1, n_kernels)  # the same memory, shape (1, N)
        self._phase = math.nan

    def evaluate(self, phase: float) -> FloatArray:
        """Γ(φ) into :attr:`gamma` (returned, a view owned by the bank)."""
        if phase != self._phase:
            trig = self._trig
            trig[0] = math.cos(phase)
            trig[1] = math.sin(phase)
            g = self.gamma
            trig.dot(self._coef, out=g)
            np.exp(g, out=g)
            self._phase = phase
        return self.gamma

    def invalidate(self) -> None:
        """Forget the cached phase (the next :meth:`evaluate` recomputes)."""
        self._phase = math.nan
