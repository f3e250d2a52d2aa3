"""The F/T sensor's low-pass filter as a discrete state-space system (pure functions).

Per channel, at the physics rate (``dt`` = physics step):

* order 1 (matched pole): ``y_k = y_{k−1} + α (x_k − y_{k−1})``, ``α = 1 − exp(−2π f_c dt)``;
* order 2: Butterworth biquad from the bilinear transform with pre-warping,
  ``K = tan(π f_c dt)``, ``b = (K², 2K², K²)/a₀``, ``a = (1, 2(K² − 1), 1 − √2 K + K²)/a₀``,
  ``a₀ = 1 + √2 K + K²`` (unit DC gain);
* order 0: no filter.

Samples are recorded one per physics step and processed as a block: :func:`block_matrices`
evaluates the same recursion in closed form (``Y = O S + T U``, ``S' = Aⁿ S + Γ U`` for the
filter's state-space form ``(A, B, C, D)``), so a block is exactly the per-sample filter, with
fewer calls.
"""

from __future__ import annotations

import math

import numpy as np


def lowpass_state_space(
    order: int, cutoff_hz: float, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Discrete state-space form ``s' = A s + B x``, ``y = C s + D x`` of the low-pass filter.

    ``order`` 1: matched-pole first order; 2: Butterworth biquad (bilinear, pre-warped), in
    transposed direct form II: ``y = b0 x + s1``, ``s1' = b1 x − a1 y + s2``,
    ``s2' = b2 x − a2 y``.
    ``order`` 0 returns an empty state (``y = x``). Every filter has unit DC gain.
    """
    if order == 0:
        return np.zeros((0, 0)), np.zeros(0), np.zeros(0), 1.0
    if order == 1:
        alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)
        return (
            np.array([[1.0 - alpha]]),
            np.array([alpha]),
            np.array([1.0 - alpha]),
            alpha,
        )
    k = math.tan(math.pi * cutoff_hz * dt)
    a0 = 1.0 + math.sqrt(2.0) * k + k * k
    b0 = k * k / a0
    b1, b2 = 2.0 * b0, b0
    a1 = 2.0 * (k * k - 1.0) / a0
    a2 = (1.0 - math.sqrt(2.0) * k + k * k) / a0
    A = np.array([[-a1, 1.0], [-a2, 0.0]])
    B = np.array([b1 - a1 * b0, b2 - a2 * b0])
    C = np.array([1.0, 0.0])
    return A, B, C, b0


def block_matrices(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closed form of ``n`` filter steps: ``Y = O S + T U`` and ``S' = Aⁿ S + Γ U``.

    Rows of ``U``/``Y`` are samples (``n × channels``), rows of ``S`` are the filter states
    (``ns × channels``). ``O_k = C Aᵏ``, ``T_kj = C A^(k−j−1) B`` (j < k), ``T_kk = D``,
    ``Γ_j = A^(n−1−j) B``.
    """
    ns = A.shape[0]
    O = np.zeros((n, ns))
    T = np.zeros((n, n))
    G = np.zeros((ns, n))
    powers = [np.eye(ns)]
    for _ in range(n):
        powers.append(powers[-1] @ A)
    for k in range(n):
        O[k] = C @ powers[k]
        T[k, k] = D
        for j in range(k):
            T[k, j] = C @ powers[k - j - 1] @ B
    for j in range(n):
        G[:, j] = powers[n - 1 - j] @ B
    return O, T, powers[n], G


def steady_state(A: np.ndarray, B: np.ndarray, value: np.ndarray) -> np.ndarray:
    """Filter state (``ns × channels``) whose output stays at ``value`` for a constant input."""
    ns = A.shape[0]
    if ns == 0:
        return np.zeros((0, value.size))
    s = np.linalg.solve(np.eye(ns) - A, B)
    return np.outer(s, value)
