"""The small-angle orientation error as a linear map (shared by the impedance and the IK), and the
spherical interpolation of quaternions (the cell's :meth:`~wiping.cell.WipingCell.move_to`).

For orientations ``R_ref`` and ``R`` (3 × 3, ``vec`` row-major), ``½ vee(R_ref Rᵀ − R R_refᵀ)``
is ``sin θ · axis`` of the rotation from ``R`` to ``R_ref`` in world axes (≈ ``θ · axis``). It is
linear in ``vec(R)`` for a fixed ``R_ref`` (:func:`orientation_error_map`), and the map is itself
linear in ``vec(R_ref)`` (:data:`ORIENT_L`).
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np

# Index pairs of the vee of the skew part of E = R_ref Rᵀ: e_i = ½ (E[a_i, b_i] − E[b_i, a_i]).
_VEE_A = np.array([2, 0, 1])
_VEE_B = np.array([1, 2, 0])


def orientation_error_map(R_ref: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``M`` (3 × 9) with ``M @ vec(R) = ½ vee(R_ref Rᵀ − R R_refᵀ)`` (``vec`` row-major).

    ``E = R_ref Rᵀ`` has ``E_ab = Σ_l R_ref[a, l] R[b, l]``, which is linear in ``vec(R)``; the
    error is ``sin θ · axis`` of the rotation from ``R`` to ``R_ref`` (world frame), ≈ ``θ · axis``.
    ``M`` is itself linear in ``vec(R_ref)``: ``vec(M) = L vec(R_ref)`` with a constant ``L``.
    """
    res = np.zeros((3, 9)) if out is None else out
    np.dot(ORIENT_L, np.ravel(R_ref), out=res.reshape(27))
    return res


def _orientation_l() -> np.ndarray:
    """The constant ``L`` (27 × 9) of :func:`orientation_error_map`."""
    L4 = np.zeros((3, 3, 3, 9))  # (component i, block b, column l) x vec(R_ref)
    for i in range(3):
        a, b = int(_VEE_A[i]), int(_VEE_B[i])
        for col in range(3):
            L4[i, b, col, 3 * a + col] += 0.5  # +½ R_ref[a, l] R[b, l]
            L4[i, a, col, 3 * b + col] -= 0.5  # −½ R_ref[b, l] R[a, l]
    L = L4.reshape(27, 9)
    L.setflags(write=False)
    return L


ORIENT_L = _orientation_l()
"""``L`` (27 × 9): ``vec(orientation_error_map(R_ref)) = L vec(R_ref)``."""


def slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions ``q0``, ``q1`` (``q0 · q1 ≥ 0``) at
    ``s`` in [0, 1]: ``(sin((1 − s) θ) q0 + sin(s θ) q1) / sin θ`` with ``cos θ = q0 · q1``
    (linear below θ = 10⁻⁹)."""
    theta = math.acos(min(float(q0 @ q1), 1.0))
    if theta < 1e-9:
        return cast(np.ndarray, q0 + s * (q1 - q0))
    out = math.sin((1.0 - s) * theta) * q0 + math.sin(s * theta) * q1
    return cast(np.ndarray, out / math.sin(theta))


__all__ = ["ORIENT_L", "orientation_error_map", "slerp"]
