"""RLS per kernel, eqs. (6)–(9): equivalence with batch weighted least squares, P bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wiping.dmp import activations, batch_lwr, batch_rls
from wiping.dmp.rls import KernelRLS, pass_gain, steady_covariance


def _run_online(
    gammas: np.ndarray,
    targets: np.ndarray,
    r: float,
    lam: float,
    p_init: float,
    p_min: float = 0.0,
    p_max: float = 1e300,
    selected: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    n = targets.shape[1]
    w = np.zeros((n, gammas.shape[1]))
    p = np.full_like(w, p_init)
    core = KernelRLS(w, p, lam, p_min, p_max, r)
    sel = core.selection(np.ones(n, bool) if selected is None else selected)
    for k, (g, f) in enumerate(zip(gammas, targets, strict=True)):
        core.learn(sel.tiled(g.reshape(1, -1), float(k)), sel.lam, f / r)
    return w, p


def _printed_eqs(
    gammas: np.ndarray,
    targets: np.ndarray,
    r: float,
    lam: float,
    p_init: float,
    p_min: float,
    p_max: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (7)–(9) exactly as printed (docs/method.md), kernel by kernel, clipping every step."""
    n, nk = targets.shape[1], gammas.shape[1]
    w = np.zeros((n, nk))
    p = np.full((n, nk), p_init)
    for g, f in zip(gammas, targets, strict=True):
        for j in range(n):
            for i in range(nk):
                pi = p[j, i]
                pi = (pi - g[i] * pi * pi * r * r / (lam + g[i] * pi * r * r)) / lam  # (8)
                pi = min(max(pi, p_min), p_max)
                e = f[j] - w[j, i] * r  # (9)
                w[j, i] += g[i] * pi * r * e  # (7)
                p[j, i] = pi
    return w, p


@settings(max_examples=60, deadline=None)
@given(
    n_kernels=st.integers(2, 30),
    n_samples=st.integers(1, 400),
    lam=st.one_of(st.just(1.0), st.floats(0.97, 1.0)),
    r=st.floats(0.3, 3.0),
    p_init=st.floats(0.05, 20.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_online_equals_batch_weighted_least_squares(
    n_kernels: int, n_samples: int, lam: float, r: float, p_init: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2 * math.pi, n_samples)
    gammas = activations(phases, n_kernels, 2.5 * n_kernels)
    targets = rng.normal(0.0, 3.0, (n_samples, 2))
    w, p = _run_online(gammas, targets, r, lam, p_init)
    w_b, p_b = batch_rls(gammas, targets, r, p_init, lam)
    assert np.abs(w - w_b).max() <= 1e-8 * max(np.abs(w_b).max(), 1e-300)
    np.testing.assert_allclose(p, np.broadcast_to(p_b, p.shape), rtol=1e-9)


def test_lambda_one_without_prior_tends_to_lwr() -> None:
    # the prior 1/P(0) is the only difference to plain LWR: it fades like 1/(P(0) Σ Γ)
    phases = np.arange(20000) * (2 * math.pi / 1000)
    gammas = activations(phases, 25, 62.5)
    f = np.stack([np.sin(phases) * 3.0, np.cos(2 * phases)], 1)
    w, _ = _run_online(gammas, f, 1.0, 1.0, 1.0)
    lwr = batch_lwr(gammas, f, 1.0)
    assert np.abs(w - lwr).max() < 1.5 / gammas.sum(axis=0).min() * np.abs(lwr).max()


@settings(max_examples=25, deadline=None)
@given(
    lam=st.floats(0.9, 1.0),
    p_min=st.floats(0.0, 0.2),
    p_max=st.floats(1.0, 3.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_matches_printed_equations_with_floor_and_ceiling(
    lam: float, p_min: float, p_max: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    k, nk = 150, 6
    # a stretch without excitation lets P wind up to the ceiling, then lots of it
    phases = np.concatenate([np.full(40, 1.0), rng.uniform(0, 2 * math.pi, k - 40)])
    gammas = activations(phases, nk, 2.5 * nk)
    targets = rng.normal(0.0, 1.0, (k, 2))
    w, p = _run_online(gammas, targets, 1.3, lam, 1.0, p_min, p_max)
    w_ref, p_ref = _printed_eqs(gammas, targets, 1.3, lam, 1.0, p_min, p_max)
    np.testing.assert_allclose(w, w_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(p, p_ref, rtol=1e-9, atol=1e-15)
    assert p.min() >= p_min and p.max() <= p_max


def test_floor_keeps_learning_alive_and_ceiling_stops_windup() -> None:
    nk = 5
    w = np.zeros((1, nk))
    p = np.ones((1, nk))
    core = KernelRLS(w, p, 1.0, 1e-3, 1.0)
    sel = core.selection(np.ones(1, bool))
    g = np.ones((1, nk))
    for k in range(5000):
        core.learn(sel.tiled(g, float(k)), sel.lam, np.array([1.0]))
    assert np.all(p == 1e-3)  # λ = 1 would give 1/5001 without the floor
    core2 = KernelRLS(np.zeros((1, nk)), np.full((1, nk), 0.5), 0.99, 0.0, 2.0)
    sel2 = core2.selection(np.ones(1, bool))
    zero = np.zeros((1, nk))
    for k in range(1000):  # no excitation: P/λ each step
        core2.learn(sel2.tiled(zero, float(k)), sel2.lam, np.array([0.0]))
    assert np.all(core2.p == 2.0)


def test_rows_outside_the_selection_are_untouched_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    gammas = activations(rng.uniform(0, 6.3, 300), 10, 25.0)
    targets = rng.normal(size=(300, 3))
    w, p = _run_online(gammas, targets, 1.0, 0.995, 1.0, selected=np.array([True, False, True]))
    assert np.all(w[1] == 0.0) and np.all(p[1] == 1.0)
    w_all, p_all = _run_online(gammas, targets, 1.0, 0.995, 1.0)
    np.testing.assert_allclose(w[[0, 2]], w_all[[0, 2]], rtol=1e-12)
    np.testing.assert_allclose(p[[0, 2]], p_all[[0, 2]], rtol=1e-12)


def test_adapt_uses_the_same_error_for_every_kernel() -> None:
    nk = 8
    w = np.zeros((2, nk))
    p = np.full((2, nk), 0.5)
    core = KernelRLS(w, p, 0.999, 0.0, 1.0, r=2.0)
    sel = core.selection(np.array([True, False]))
    g = activations(1.0, nk, 20.0)
    e = np.array([0.3, 7.0])
    core.adapt(sel.tiled(g.reshape(1, -1), 0.0), sel.lam, e / 2.0)
    p_new = 0.5 / (0.999 + g * 4.0 * 0.5)  # eq. (8)
    np.testing.assert_allclose(w[0], g * p_new * 2.0 * 0.3, rtol=1e-13)  # eq. (7)
    np.testing.assert_allclose(p[0], p_new, rtol=1e-13)
    assert np.all(w[1] == 0.0) and np.all(p[1] == 0.5)


def test_kernel_rls_reads_p_through_a_flat_view() -> None:
    """The allocation-free min/max of P needs P contiguous; a strided P is refused up front."""
    p = np.ones((4, 3)).T  # shape (3, 4), Fortran order
    with pytest.raises(ValueError, match=r"^KernelRLS needs a C-contiguous P"):
        KernelRLS(np.zeros((3, 4)), p, 0.99, 0.05, 1.0)
    q = np.full((2, 5), 0.5)
    core = KernelRLS(np.zeros((2, 5)), q, 0.99, 0.05, 1.0)
    q[1, 3] = 0.06  # written from outside, then reset_bounds
    core.reset_bounds()
    assert (core.lo, core.hi) == (0.06, 0.5)


def test_steady_covariance_is_the_fixed_point_of_eq8_under_periodic_excitation() -> None:
    """Without the floor, the RLS's P of a kernel excited once per period (n_T = 500, λ = 0.999,
    r = 2) settles at p̄ = (1 − λ)/(r² Γ̄) (to the ripple within a period); floor and cap bound it."""
    h, lam, r, n_t = 62.5, 0.999, 2.0, 500
    pbar = steady_covariance(h, lam, 0.0, 1e300, r)
    phases = 2.0 * np.pi * np.arange(60 * n_t) / n_t
    gammas = np.exp(h * (np.cos(phases) - 1.0)).reshape(-1, 1)  # one kernel at φ = 0
    _, p = _run_online(gammas, np.zeros((gammas.shape[0], 1)), r, lam, 1.0)
    assert p[0, 0] == pytest.approx(pbar, rel=0.02)
    assert steady_covariance(h, lam, 0.05, 1.0, r) == 0.05
    assert steady_covariance(h, 0.9, 0.0, 0.2, r) == 0.2
    assert steady_covariance(h, lam, 0.0, 1e300, 1.0) == pytest.approx(4.0 * pbar, rel=1e-12)


def _pass_gain_reference(
    width: float, n: int, forgetting: float, p_min: float, p_max: float, r: float
) -> float:
    """pass_gain's recursion as its docstring states it, with min and max (the twin that the
    inlined loop must equal to the bit)."""
    phase = math.pi + 2.0 * math.pi * np.arange(n) / n
    gamma_r2 = (r * r * np.exp(width * (np.cos(phase) - 1.0))).tolist()
    p, total = p_max, 0.0
    for _ in range(1000):
        start, total = p, 0.0
        for q in gamma_r2:
            p = min(max(p / (forgetting + q * p), p_min), p_max)
            total += q * p
        if abs(p - start) <= 1e-12 * p:
            break
    return total


@pytest.mark.parametrize(
    ("width", "forgetting", "p_min", "p_max", "r"),
    [(62.5, 0.9995, 0.05, 1.0, 1.0), (40.0, 0.999, 0.0, 1.0, 2.0), (62.5, 0.9995, 0.3, 0.2, 1.0)],
)
def test_pass_gain_is_its_min_max_recursion_to_the_bit(
    width: float, forgetting: float, p_min: float, p_max: float, r: float
) -> None:
    """The loop without min and max calls gives the recursion's own bits, for every whole n_T
    the tempo governor visits (and with a floor above the ceiling, where the order matters)."""
    for n in range(300, 1300, 37):
        ours = pass_gain(width, n, forgetting, p_min, p_max, r)
        assert ours == _pass_gain_reference(width, n, forgetting, p_min, p_max, r)
