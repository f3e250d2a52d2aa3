"""The batch fits: the forcing target of eq. (6), the closed-form regressions, the fit of a
demonstration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.dmp import activations, batch_ls, forcing_target


def test_batch_ls_reproduces_a_representable_forcing_term() -> None:
    phases = np.linspace(0, 2 * math.pi, 500, endpoint=False)
    g = activations(phases, 12, 30.0)
    w_true = np.random.default_rng(1).normal(size=(2, 12))
    f = 0.7 * (g @ w_true.T) / g.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(batch_ls(g, f, 0.7), w_true, rtol=1e-8, atol=1e-8)


def test_forcing_target_eq6() -> None:
    f = forcing_target(np.array(0.1), np.array(0.4), np.array(-2.0), np.array(0.05), 2.0, 8.0, 2.0)
    assert f == pytest.approx(-2.0 / 4.0 - 8.0 * (2.0 * (0.05 - 0.1) - 0.4 / 2.0))
