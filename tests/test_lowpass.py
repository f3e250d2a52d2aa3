"""The F/T sensor's low-pass filter (wiping.control.lowpass): gain, cut-off, block form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.control.lowpass import block_matrices, lowpass_state_space, steady_state


@pytest.mark.parametrize("order", [1, 2])
def test_lowpass_has_unit_dc_gain_and_cutoff(order: int) -> None:
    dt, fc = 1e-3, 20.0
    A, B, C, D = lowpass_state_space(order, fc, dt)
    for f, expect in ((0.0, 1.0), (fc, 1.0 / math.sqrt(2.0))):
        z = np.exp(1j * 2 * math.pi * f * dt)
        H = C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D
        if order == 2 or f == 0.0:  # first order (matched pole) is -3 dB only approximately
            assert abs(abs(H) - expect) < 1e-9
        else:
            assert abs(abs(H) - expect) < 0.02


@pytest.mark.parametrize("order", [0, 1, 2])
def test_block_filter_equals_sample_by_sample(order: int) -> None:
    A, B, C, D = lowpass_state_space(order, 15.0, 1e-3)
    rng = np.random.default_rng(1)
    u = rng.normal(size=(12, 6))
    s = rng.normal(size=(A.shape[0], 6))
    # sample by sample
    y_seq = np.zeros_like(u)
    state = s.copy()
    for k in range(12):
        y_seq[k] = C @ state + D * u[k] if order else u[k]
        if order:
            state = A @ state + np.outer(B, u[k])
    # closed form for a block of 12
    O, T, An, Gam = block_matrices(A, B, C, D, 12)
    y_blk = T @ u + O @ s
    np.testing.assert_allclose(y_blk, y_seq, atol=1e-12)
    np.testing.assert_allclose(An @ s + Gam @ u, state, atol=1e-12)
    # steady state is a fixed point with output = input
    v = np.arange(6.0)
    ss = steady_state(A, B, v)
    if order:
        np.testing.assert_allclose(C @ ss + D * v, v, atol=1e-12)
        np.testing.assert_allclose(A @ ss + np.outer(B, v), ss, atol=1e-12)
