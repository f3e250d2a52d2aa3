"""Derivatives of a periodic record: spectral and periodic central differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.dmp import periodic_derivatives


def _signal(k: int) -> tuple[np.ndarray, float, np.ndarray, np.ndarray, np.ndarray]:
    period = 2.0
    dt = period / k
    t = np.arange(k) * dt
    w = 2 * math.pi / period
    y = np.stack([np.sin(w * t) + 0.3 * np.cos(2 * w * t + 0.4), 0.05 * np.sin(3 * w * t)], 1)
    yd = np.stack(
        [w * np.cos(w * t) - 0.6 * w * np.sin(2 * w * t + 0.4), 0.15 * w * np.cos(3 * w * t)], 1
    )
    ydd = np.stack(
        [
            -(w**2) * np.sin(w * t) - 1.2 * w**2 * np.cos(2 * w * t + 0.4),
            -0.45 * w**2 * np.sin(3 * w * t),
        ],
        1,
    )
    return y, dt, t, yd, ydd


@pytest.mark.parametrize("k", [200, 201])
def test_fft_is_exact_for_band_limited_signals(k: int) -> None:
    y, dt, _, yd, ydd = _signal(k)
    d1, d2 = periodic_derivatives(y, dt, "fft")
    np.testing.assert_allclose(d1, yd, atol=1e-10)
    np.testing.assert_allclose(d2, ydd, atol=1e-9)


def test_central_is_fourth_order_and_has_no_wrap_artefact() -> None:
    errs = []
    for k in (250, 500):
        y, dt, _, yd, ydd = _signal(k)
        d1, d2 = periodic_derivatives(y, dt, "central")
        e1, e2 = np.abs(d1 - yd), np.abs(d2 - ydd)
        # the first and last samples are as accurate as the middle ones (periodic stencil)
        assert max(e1[:2].max(), e1[-2:].max()) <= 1.5 * e1.max() / 1.0
        errs.append((e1.max(), e2.max()))
    assert 13.0 < errs[0][0] / errs[1][0] < 19.0
    assert 13.0 < errs[0][1] / errs[1][1] < 19.0


def test_one_dimensional_input() -> None:
    y, dt, _, yd, _ = _signal(100)
    d1, _ = periodic_derivatives(y[:, 0], dt)
    np.testing.assert_allclose(d1, yd[:, 0], atol=1e-9)


def test_errors() -> None:
    with pytest.raises(ConfigError, match=r"^method must be one of 'fft', 'central', got 'x'$"):
        periodic_derivatives(np.zeros(10), 0.1, "x")
    with pytest.raises(ConfigError, match=r"^dt must be > 0, got 0$"):
        periodic_derivatives(np.zeros(10), 0.0)
    with pytest.raises(ConfigError, match=r"^y must have at least 5 samples, got 4$"):
        periodic_derivatives(np.zeros(4), 0.1)
    with pytest.raises(ConfigError, match=r"^y must be 1-D or 2-D, got 3 dimensions$"):
        periodic_derivatives(np.zeros((5, 2, 2)), 0.1)
