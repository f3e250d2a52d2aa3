"""The batch fits: the forcing target of eq. (6), the closed-form regressions, the fit of a
demonstration."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from dmp_demo import CENTRE, DT, OMEGA, PER, T, amplitude, demo, learning_params

from wiping import ConfigError
from wiping.dmp import (
    AdaptiveFrequencyOscillator,
    AFOParams,
    PeriodicDMP,
    activations,
    batch_ls,
    forcing_target,
)


def test_batch_ls_reproduces_a_representable_forcing_term() -> None:
    phases = np.linspace(0, 2 * math.pi, 500, endpoint=False)
    g = activations(phases, 12, 30.0)
    w_true = np.random.default_rng(1).normal(size=(2, 12))
    f = 0.7 * (g @ w_true.T) / g.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(batch_ls(g, f, 0.7), w_true, rtol=1e-8, atol=1e-8)


def test_forcing_target_eq6() -> None:
    f = forcing_target(np.array(0.1), np.array(0.4), np.array(-2.0), np.array(0.05), 2.0, 8.0, 2.0)
    assert f == pytest.approx(-2.0 / 4.0 - 8.0 * (2.0 * (0.05 - 0.1) - 0.4 / 2.0))


# ------------------------------------------------------------- batch fit of a demonstration
def _batch_error(method: str, integrator: str = "euler") -> np.ndarray:
    dmp = PeriodicDMP(learning_params(integrator=integrator), goal=CENTRE, omega=2.0)
    t = np.arange(PER) * DT
    fit = dmp.fit_batch(t, demo(t)[0], method=method)
    assert fit.omega == pytest.approx(OMEGA) and fit.period == pytest.approx(T)
    assert dmp.omega == pytest.approx(OMEGA)
    dmp.set_mode(range(3), "repeat")
    ys = np.array([dmp.step(DT).copy() for _ in range(2 * PER)])
    ref = demo((np.arange(2 * PER) + 1) * DT)[0]
    return np.sqrt(np.mean((ys[PER:] - ref[PER:]) ** 2, axis=0)) / amplitude()


@pytest.mark.parametrize("integrator", ["euler", "exact"])
def test_batch_fit_reaches_half_a_percent(integrator: str) -> None:
    """Global least squares of eq. (3) on one demonstrated period (measured: 0.16 %)."""
    err = _batch_error("ls", integrator)
    assert np.all(err <= 0.005), err


@pytest.mark.xfail(
    strict=True,
    reason="batch locally weighted regression (the fixed point of eq. (9)) with N = 25, "
    "h = 2.5 N has a smoothing bias of 1.40 / 2.02 / 1.53 % (x / y / z)",
)
def test_batch_lwr_fit_reaches_half_a_percent() -> None:
    err = _batch_error("lwr")
    assert np.all(err <= 0.005), err


# ------------------------------------------------------------- batch fit: extreme inputs
K_FIT = 100
T_FIT = np.arange(K_FIT) * 0.01
S_FIT = np.sin(2 * math.pi * np.arange(K_FIT) / K_FIT)


@pytest.mark.parametrize(
    ("t", "y", "kwargs", "expected"),
    [
        pytest.param(
            np.arange(K_FIT) * 1e-300,
            S_FIT,
            {},
            "t must be spaced by at least 1e-09 s, got dt = 1e-300",
            id="dt-tiny",
        ),
        pytest.param(
            1e300 + np.arange(K_FIT) * 1e298,
            S_FIT,
            {},
            "t must lie in [-1e+12, 1e+12] s, got 1.99e+300",
            id="t-huge",
        ),
        pytest.param(
            T_FIT - 1e13, S_FIT, {}, "t must lie in [-1e+12, 1e+12] s, got -1e+13", id="t-negative"
        ),
        pytest.param(
            T_FIT,
            1e308 * S_FIT,
            {},
            "y_demo must lie in [-1e+100, 1e+100], got 1e+308",
            id="y-huge",
        ),
        pytest.param(
            T_FIT, S_FIT, {"n_periods": 51}, "n_periods must be in [1, 50], got 51", id="periods"
        ),
        pytest.param(
            T_FIT, S_FIT, {"n_periods": True}, "n_periods must be an integer, got True", id="bool"
        ),
        pytest.param(
            T_FIT,
            S_FIT,
            {"derivative": "spline"},
            "derivative must be one of 'fft', 'central', got 'spline'",
            id="derivative",
        ),
        pytest.param(T_FIT + 0j, S_FIT, {}, "t must be an array of real numbers", id="t-complex"),
        pytest.param(
            T_FIT, S_FIT + 1j, {}, "y_demo must be an array of real numbers", id="y-complex"
        ),
        pytest.param(
            T_FIT, ["0.5"] * K_FIT, {}, "y_demo must be an array of real numbers", id="y-str"
        ),
        pytest.param(
            T_FIT, [None] * K_FIT, {}, "y_demo must be an array of real numbers", id="y-none"
        ),
        pytest.param(
            [str(v) for v in T_FIT], S_FIT, {}, "t must be an array of real numbers", id="t-str"
        ),
    ],
)
def test_fit_batch_refuses_extreme_inputs(
    t: object, y: object, kwargs: dict[str, object], expected: str
) -> None:
    dmp = PeriodicDMP(learning_params(), [0.0], 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning (overflow, invalid value) either
        with pytest.raises(ConfigError) as info:
            dmp.fit_batch(t, y, **kwargs)  # type: ignore[arg-type]
    assert str(info.value) == expected


def test_fit_batch_refuses_an_int_too_large_for_a_float() -> None:
    dmp = PeriodicDMP(learning_params(), [0.0], 1.0)
    with pytest.raises(ConfigError, match=r"^n_periods must be in \[1, 50\], got 1000+$"):
        dmp.fit_batch(T_FIT, S_FIT, n_periods=10**400)


def test_fit_batch_refuses_kernels_no_sample_reaches() -> None:
    """Very narrow kernels between few samples: Σk Γik = 0, so eq. (3) would divide 0 by 0."""
    dmp = PeriodicDMP(learning_params(n_kernels=500, width_factor=100.0), [0.0], 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ConfigError) as info:
            dmp.fit_batch(np.arange(5) * 0.1, np.zeros(5))
    assert str(info.value) == (
        "t must sample every kernel: kernel 15 of 500 is never active "
        "(use more samples or wider kernels)"
    )


def test_fit_batch_overflow_is_a_config_error_and_changes_nothing() -> None:
    """A fit that overflows anyway (a tiny amplitude r) raises and leaves the DMP as it was."""
    dmp = PeriodicDMP(learning_params(), [0.2], 1.0, phase=0.5)
    dmp.amplitude = 1e-300
    before = (dmp.weights.copy(), dmp.P.copy(), dmp.goal, dmp.y.copy(), dmp.z.copy(), dmp.omega)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ConfigError) as info:
            dmp.fit_batch(T_FIT, 1e100 * S_FIT, set_goal=True)
    assert str(info.value) == (
        "y_demo cannot be fitted: the fit overflows "
        "(max |y_demo| = 1e+100, dt = 0.01 s, amplitude r = 1e-300)"
    )
    after = (dmp.weights, dmp.P, dmp.goal, dmp.y, dmp.z, dmp.omega)
    for a, b in zip(before, after, strict=True):
        assert np.array_equal(a, b)


def test_fit_batch_with_an_oscillator_out_of_its_bounds_changes_nothing() -> None:
    """Ω of the demonstration outside the AFO's bounds: ConfigError before anything is set."""
    afo = AdaptiveFrequencyOscillator(2.0, AFOParams(omega_min=1.0, omega_max=3.0))
    dmp = PeriodicDMP(learning_params(), [0.2], None, phase_source=afo)
    with pytest.raises(ConfigError) as info:
        dmp.fit_batch(T_FIT, S_FIT, set_goal=True)  # Ω = 2π / 1 s
    assert str(info.value) == "omega must be in [1, 3] (AFO bounds), got 6.28319"
    assert np.all(dmp.weights == 0.0) and dmp.goal[0] == 0.2 and dmp.omega == 2.0
