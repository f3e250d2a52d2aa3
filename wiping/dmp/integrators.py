"""One time step of the transformation system, eqs. (1)–(2), as a 2×3 matrix.

In the phase time s = Ω t, with K = αz βz and the input u = αz βz g + f(φ) + d (d the
optional coupling term of eq. (15)), eqs. (1)–(2) are linear::

    d/ds [y, z] = A [y, z] + [0, u],   A = [[0, 1], [−K, −αz]]

A step of length dt is τ = Ω dt in s, and both integrators are ``[y, z] ← S @ [y, z, u]``
with a 2×3 matrix S(τ), so the step of all DOFs is one matrix product:

- ``"euler"`` (semi-implicit): z ← z + τ (u − K y − αz z), then y ← y + τ z (new z)::

      S = [[1 − τ²K, τ(1 − τ αz), τ²],
           [−τK,     1 − τ αz,    τ ]]

  Stable for τ below :func:`wiping.dmp.params.euler_step_limit` (0.207 for αz = 8, βz = 2).
- ``"exact"``: the exact solution with u held constant over the step (zero-order hold),
  S = [Φ, A⁻¹(Φ − I) e₂] with Φ = exp(τA) in closed form (Cayley–Hamilton: a critically
  damped, under- or over-damped 2×2 system). Stable for every τ.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def euler_matrix(tau: float, alpha: float, stiffness: float, out: FloatArray) -> FloatArray:
    """S(τ) of the semi-implicit Euler step into ``out`` (2, 3)."""
    k = stiffness
    damp = 1.0 - tau * alpha
    out[0, 0] = 1.0 - tau * tau * k
    out[0, 1] = tau * damp
    out[0, 2] = tau * tau
    out[1, 0] = -tau * k
    out[1, 1] = damp
    out[1, 2] = tau
    return out


def _ch_sh(q2: float) -> tuple[float, float]:
    """(cosh q, sinh q / q) for q = sqrt(q2), continued to q2 < 0 (cos, sin/|q|)."""
    if abs(q2) < 1e-6:
        return 1.0 + q2 / 2.0 + q2 * q2 / 24.0, 1.0 + q2 / 6.0 + q2 * q2 / 120.0
    if q2 > 0.0:
        q = math.sqrt(q2)
        return math.cosh(q), math.sinh(q) / q
    q = math.sqrt(-q2)
    return math.cos(q), math.sin(q) / q


def exact_matrix(tau: float, alpha: float, stiffness: float, out: FloatArray) -> FloatArray:
    """S(τ) of the exact zero-order-hold step into ``out`` (2, 3)."""
    k = stiffness
    s = -0.5 * alpha * tau
    q2 = tau * tau * (0.25 * alpha * alpha - k)
    ch, sh = _ch_sh(q2)
    es = math.exp(s)
    half = 0.5 * alpha * tau
    p11 = es * (ch + sh * half)
    p12 = es * sh * tau
    p21 = -es * sh * tau * k
    p22 = es * (ch - sh * half)
    out[0, 0] = p11
    out[0, 1] = p12
    out[0, 2] = (1.0 - p22 - alpha * p12) / k
    out[1, 0] = p21
    out[1, 1] = p22
    out[1, 2] = p12
    return out


def step_matrix(
    integrator: str, tau: float, alpha: float, stiffness: float, out: FloatArray | None = None
) -> FloatArray:
    """S(τ) for ``integrator`` in {"euler", "exact"} (a new (2, 3) array if ``out`` is None)."""
    buf = np.zeros((2, 3)) if out is None else out
    if integrator == "euler":
        return euler_matrix(tau, alpha, stiffness, buf)
    return exact_matrix(tau, alpha, stiffness, buf)
