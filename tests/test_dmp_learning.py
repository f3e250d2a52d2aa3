"""Online learning of the weights, every DOF by its mode: the learning criteria of issue 3
(eqs. (6)–(9)), the equivalence with batch weighted least squares, external errors (eqs. (7)–(8)),
the one-pass mixed update, restarts, the steady covariance and the error footprint (eq. (7b)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmp_demo import CENTRE, DT, OMEGA, PER, amplitude, demo, learn_and_record, learning_params
from hypothesis import given, settings
from hypothesis import strategies as st

from wiping import ConfigError
from wiping.dmp import DMPParams, PeriodicDMP, activations, batch_rls, forcing_target, rls


def run_online(
    params: DMPParams, periods: int, change_at_period: int | None = None
) -> list[np.ndarray]:
    """Learn online from rest at the goal; relative RMS error of y in every period."""
    dmp = PeriodicDMP(params, goal=CENTRE, omega=OMEGA)
    n = periods * PER
    t = np.arange(n + 1) * DT
    ref = {s: demo(t, s) for s in ("A", "B")}
    shape = ["A"] * (n + 1)
    if change_at_period is not None:
        shape[change_at_period * PER :] = ["B"] * (n + 1 - change_at_period * PER)
    ys = np.empty((n, 3))
    target = np.empty((n, 3))
    for k in range(n):
        y, yd, ydd = ref[shape[k]]
        dmp.learn_from_reference(y[k], yd[k], ydd[k])
        ys[k] = dmp.step(DT)
        target[k] = ref[shape[k + 1]][0][k + 1]
    amp = amplitude(shape[-1])
    return [
        np.sqrt(np.mean((ys[i * PER : (i + 1) * PER] - target[i * PER : (i + 1) * PER]) ** 2, 0))
        / amp
        for i in range(periods)
    ]


# ----------------------------------------------------------------------------- learning
@pytest.mark.parametrize(
    "kwargs",
    [
        pytest.param({"learning_error": "global"}, id="global-euler"),
        pytest.param({"learning_error": "global", "integrator": "exact"}, id="global-exact"),
        pytest.param(
            {},
            id="paper-eq9-local",
            marks=pytest.mark.xfail(
                strict=True,
                reason="eq. (9) is locally weighted regression; with N = 25, h = 2.5 N its "
                "smoothing bias and its within-visit tracking at λ = 0.9995 leave 1.85 / 2.44 / "
                "1.99 % (x / y / z) in period 5; N = 75 still gives 0.94 / 1.15 / 0.99 %",
            ),
        ),
    ],
)
def test_online_learning_reaches_1_percent_within_5_periods(kwargs: dict[str, str]) -> None:
    errors = run_online(learning_params(**kwargs), periods=5)  # type: ignore[arg-type]
    assert np.all(errors[-1] <= 0.01), errors[-1]
    assert np.all(errors[-1] < errors[0])


def test_lambda_one_online_equals_batch_weighted_least_squares() -> None:
    """λ = 1: the weights after 5 periods are the batch WLS solution with the same prior.

    Per-kernel RLS started at w = 0, P = P0 minimises Σk Γik (f_k − r wi)² + wi²/P0, so
    "the batch solution" it equals exactly is that ridge-regularised WLS (batch_rls); the
    prior's share 1/(P0 Σk Γik) is 0.4 % here, so plain LWR differs at that level.
    """
    params = learning_params(forgetting=1.0, r=0.8)
    dmp = PeriodicDMP(params, goal=CENTRE, omega=OMEGA)
    t = np.arange(5 * PER) * DT
    y, yd, ydd = demo(t)
    phases = learn_and_record(dmp, t, y, yd, ydd)
    wrapped = np.angle(np.exp(1j * (phases - OMEGA * t)))
    assert np.abs(wrapped).max() < 1e-9
    gammas = activations(phases, params.n_kernels, params.width)
    f = forcing_target(y, yd, ydd, CENTRE, OMEGA, params.alpha_z, params.beta)
    w_b, p_b = batch_rls(gammas, f, 0.8, params.p_init, 1.0)
    rel = np.abs(dmp.weights - w_b).max() / np.abs(w_b).max()
    assert rel <= 1e-8, rel
    np.testing.assert_allclose(dmp.P, np.broadcast_to(p_b, dmp.P.shape), rtol=1e-8)


@settings(max_examples=15, deadline=None)
@given(
    n_kernels=st.integers(2, 30),
    lam=st.one_of(st.just(1.0), st.floats(0.99, 1.0)),
    r=st.floats(0.5, 2.0),
    omega=st.floats(1.0, 6.0),
    n_steps=st.integers(10, 1500),
    learning_error=st.just("local"),
)
def test_property_online_equals_batch_through_the_dmp(
    n_kernels: int, lam: float, r: float, omega: float, n_steps: int, learning_error: str
) -> None:
    params = learning_params(
        n_kernels=n_kernels,
        forgetting=lam,
        r=r,
        p_min=0.0,
        p_max=1e12,
        learning_error=learning_error,
    )
    dmp = PeriodicDMP(params, goal=[0.1, -0.2], omega=omega, phase=1.0)
    t = np.arange(n_steps) * DT
    y = np.stack([np.sin(omega * t), 0.3 * np.cos(2 * omega * t)], 1)
    yd = np.stack([omega * np.cos(omega * t), -0.6 * omega * np.sin(2 * omega * t)], 1)
    ydd = np.stack([-(omega**2) * np.sin(omega * t), -1.2 * omega**2 * np.cos(2 * omega * t)], 1)
    phases = learn_and_record(dmp, t, y, yd, ydd)
    gammas = activations(phases, n_kernels, params.width)
    f = forcing_target(y, yd, ydd, np.array([0.1, -0.2]), omega, params.alpha_z, params.beta)
    w_b, p_b = batch_rls(gammas, f, r, params.p_init, lam)
    assert np.abs(dmp.weights - w_b).max() <= 1e-8 * np.abs(w_b).max()
    np.testing.assert_allclose(dmp.P, np.broadcast_to(p_b, dmp.P.shape), rtol=1e-8)


@pytest.mark.parametrize(
    "kwargs",
    [
        pytest.param({"learning_error": "global"}, id="global"),
        pytest.param(
            {},
            id="paper-eq9-local",
            marks=pytest.mark.xfail(
                strict=True,
                reason="eq. (9) with N = 25 and λ = 0.999: 2.81 / 4.37 / 2.32 % (x / y / z) five "
                "periods after the change (N = 50: 1.78 / 2.96 / 1.47 %)",
            ),
        ),
    ],
)
def test_relearning_after_a_shape_change(kwargs: dict[str, str]) -> None:
    """λ = 0.999 (memory ≈ one period): below 2 % within 5 periods of the change."""
    errors = run_online(
        learning_params(forgetting=0.999, **kwargs),  # type: ignore[arg-type]
        periods=10,
        change_at_period=5,
    )
    assert np.all(errors[5] > 0.05)  # the change is large
    assert np.all(errors[9] < 0.02), errors[9]


# ---------------------------------------------------------------------------- modes
def test_modes_route_the_updates() -> None:
    dmp = PeriodicDMP(learning_params(), np.zeros(3), OMEGA)
    assert dmp.modes == ("learn", "learn", "learn")
    dmp.set_mode([1], "adapt")
    dmp.set_mode(2, "repeat")
    ref = np.ones(3)
    for _ in range(300):
        dmp.learn_from_reference(ref, ref, ref)
        dmp.update_from_error(np.full(3, 2.0))
        dmp.step(DT)
    w = dmp.weights
    assert np.abs(w[0]).max() > 0 and np.abs(w[1]).max() > 0
    assert np.all(w[2] == 0.0) and np.all(dmp.P[2] == 1.0)
    # DOF 1 saw only the external error: w = Σ Γ P r e, positive
    assert np.all(w[1] >= 0.0)
    # DOF 0 saw only the reference: its target is f = ÿ/Ω² + αβ y + α ẏ/Ω = 1/π² + 16 + 8/π
    # (the kernels just ahead of the phase have not been visited yet: f(φ) lags by ~8 %)
    assert 0.85 < dmp.forcing()[0] / (1 / math.pi**2 + 16 + 8 / math.pi) < 1.0


def test_update_from_error_is_eq_7_8_with_one_error_for_all_kernels() -> None:
    params = learning_params(r=2.0, forgetting=0.99, p_max=10.0)
    dmp = PeriodicDMP(params, np.zeros(2), OMEGA, phase=0.7)
    dmp.set_mode([0, 1], "adapt")
    g = dmp.activations()
    dmp.update_from_error(np.array([0.5, -1.0]))
    p_new = 1.0 / (0.99 + g * 4.0)
    np.testing.assert_allclose(dmp.P[0], p_new, rtol=1e-14)
    np.testing.assert_allclose(dmp.weights, np.outer([0.5, -1.0], g * p_new * 2.0), rtol=1e-13)


@pytest.mark.parametrize("error", ["local", "global"])
@pytest.mark.parametrize("p_min", [0.05, 1e-4])
def test_mixed_update_is_learn_then_adapt_in_one_pass(error: str, p_min: float) -> None:
    """With DOFs learning and DOFs adapted, update() does both in one pass (KernelRLS.mixed):
    the same weights and P as learn_from_reference() followed by update_from_error(), the
    learning rows bit for bit, the adapted ones to rounding (floor binding or not)."""
    params = DMPParams(learning_error=error, p_min=p_min)
    one, two = (PeriodicDMP(params, goal=np.zeros(5), omega=math.pi) for _ in range(2))
    for dmp in (one, two):
        dmp.set_mode([0], "repeat")
        dmp.set_mode([1, 2], "adapt")
        dmp.set_mode([3, 4], "learn")
    rng = np.random.default_rng(4)
    for _ in range(1500):
        y, yd, ydd, e = rng.normal(size=(4, 5))
        one.update(y, yd, ydd, e)
        two.learn_from_reference(y, yd, ydd)
        two.update_from_error(e)
        one.step(0.004)
        two.step(0.004)
    np.testing.assert_array_equal(one.P, two.P)
    np.testing.assert_allclose(one.weights, two.weights, rtol=0, atol=1e-12)
    if error == "local":
        np.testing.assert_array_equal(one.weights[3:], two.weights[3:])
    np.testing.assert_array_equal(one.weights[0], np.zeros(25))


# --- restart of learning (a law taking a DOF over) ---------------------------------------------


def test_restart_learning_takes_p_or_the_fresh_p_init() -> None:
    """The DMP's own restart gives Pi(0); a given P must lie within [p_min, p_max], and a bad P
    or mode changes nothing."""
    dmp = PeriodicDMP(DMPParams(), goal=[0.0, 0.0], omega=math.pi)
    dmp.restart_learning([0], "adapt", 0.2)
    np.testing.assert_array_equal(dmp.P[0], 0.2)
    dmp.restart_learning([1], "learn")
    np.testing.assert_array_equal(dmp.P[1], dmp.params.p_init)
    with pytest.raises(ConfigError, match=r"^p must be in \[0\.05, 1\], got 2$"):
        dmp.restart_learning([0], "adapt", 2.0)
    with pytest.raises(ConfigError, match=r"^mode"):
        dmp.restart_learning([0], "wipe", 0.1)
    assert dmp.modes == ("adapt", "learn")
    np.testing.assert_array_equal(dmp.P[0], 0.2)


def test_steady_covariance_is_the_floor_or_the_forgetting_fixed_point() -> None:
    """p̄ = min(max(p_min, (1 − λ)/(r² Γ̄)), p_max): the floor at the defaults, the fixed point of
    (8) without it (where pass_gain's G = r² p̄ n_T Γ̄ ≈ (1 − λ) n_T), capped at p_max."""
    assert PeriodicDMP(DMPParams(), goal=[0.0], omega=1.0).steady_covariance() == 0.05
    gbar = rls.mean_activation(62.5, 500)
    low = PeriodicDMP(DMPParams(p_min=0.0, forgetting=0.999), goal=[0.0], omega=1.0)
    assert low.amplitude == 1.0
    assert low.steady_covariance() == pytest.approx(0.001 / gbar, rel=1e-12)
    assert low.steady_covariance() * 500 * gbar == pytest.approx(
        rls.pass_gain(62.5, 500, 0.999, 0.0, 1.0), rel=0.01
    )
    capped = PeriodicDMP(DMPParams(p_min=0.0, forgetting=0.9), goal=[0.0], omega=1.0)
    assert capped.steady_covariance() == 1.0


# --- error footprint, eq. (7b) ------------------------------------------------------------------


def test_error_footprint_spreads_the_same_total_gain_over_a_wider_window() -> None:
    from wiping.dmp.kernels import activations, kernel_centres

    params = DMPParams()
    plain = PeriodicDMP(params, goal=[0.0, 0.0], omega=math.pi, phase=1.0)
    wide = PeriodicDMP(params, goal=[0.0, 0.0], omega=math.pi, phase=1.0)
    for d in (plain, wide):
        d.set_mode([0, 1], "adapt")
    wide.set_error_footprint([0], 0.25)
    plain.update_from_error([0.01, 0.01])
    wide.update_from_error([0.01, 0.01])
    # y (no footprint) is updated as before; x by Γ̃ = exp(16 (cos(φ − c) − 1)) · ΣΓ / ΣΓ̃
    np.testing.assert_array_equal(wide.weights[1], plain.weights[1])
    gamma = activations(1.0, params.n_kernels, params.width)
    wider = np.exp(16.0 * (np.cos(1.0 - kernel_centres(params.n_kernels)) - 1.0))
    wider *= gamma.sum() / wider.sum()
    p0 = params.p_init
    expected = wider * np.minimum(p0 / (params.forgetting + wider * p0), params.p_ceiling) * 0.01
    np.testing.assert_allclose(wide.weights[0], expected, rtol=1e-9, atol=1e-15)
    assert wide.weights[0].sum() > 0.0
    assert np.count_nonzero(wide.weights[0] > 1e-4) > np.count_nonzero(plain.weights[0] > 1e-4)
    wide.set_error_footprint([0], None)  # back to eq. (7): Γ P' e with P' = P / (λ + Γ P)
    before, p_before = wide.weights.copy(), wide.P.copy()
    wide.update_from_error([0.01, 0.0])
    p_new = np.minimum(p_before[0] / (params.forgetting + gamma * p_before[0]), params.p_ceiling)
    increment = wide.weights[0] - before[0]
    np.testing.assert_allclose(increment, gamma * p_new * 0.01, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("spread", [0.0, -1.0, 3.2])
def test_error_footprint_refuses_widths_outside_0_pi(spread: float) -> None:
    dmp = PeriodicDMP(DMPParams(), goal=[0.0], omega=math.pi)
    with pytest.raises(ConfigError, match=r"^spread_rad must be in \(0, 3\.14159\], got "):
        dmp.set_error_footprint([0], spread)
