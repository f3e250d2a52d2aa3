"""PeriodicDMP: learning criteria of issue 3, periodicity, save/load/continue, modes, errors.

The demonstration: 3 DOFs, each with two harmonics, T = 2 s (Ω = π), the x stroke ±0.12 m
about x = 0.55 m, sampled at 500 Hz. Errors are RMS over one period, relative to each DOF's
amplitude (largest deviation from its centre).
"""

from __future__ import annotations

import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from dmp_demo import CENTRE, DT, OMEGA, PER, amplitude, demo, learning_params
from hypothesis import given, settings
from hypothesis import strategies as st

from wiping import ConfigError, StateFileError
from wiping.dmp import (
    AdaptiveFrequencyOscillator,
    AFOParams,
    ConstantPhase,
    DMPParams,
    PeriodicDMP,
    activations,
    batch_rls,
    forcing_target,
    rls,
)
from wiping.dmp.rls import KernelRLS


def test_demonstration_is_as_specified() -> None:
    y, yd, ydd = demo(np.arange(PER + 1) * DT)
    assert amplitude()[0] == pytest.approx(0.12, rel=1e-5)  # stroke ±0.12 m (sampled)
    np.testing.assert_allclose(y[0], y[-1], atol=1e-12)  # T = 2 s
    # derivatives consistent
    np.testing.assert_allclose(np.gradient(y, DT, axis=0)[1:-1], yd[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(yd, DT, axis=0)[1:-1], ydd[1:-1], atol=1e-3)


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


def _learn_and_record(
    dmp: PeriodicDMP, t: np.ndarray, y: np.ndarray, yd: np.ndarray, ydd: np.ndarray
) -> np.ndarray:
    phases = np.empty(t.size)
    for k in range(t.size):
        phases[k] = dmp.phase
        dmp.learn_from_reference(y[k], yd[k], ydd[k])
        dmp.step(DT)
    return phases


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
    phases = _learn_and_record(dmp, t, y, yd, ydd)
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
    phases = _learn_and_record(dmp, t, y, yd, ydd)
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


# -------------------------------------------------------------------------- periodicity
def test_frozen_output_is_periodic_after_learning() -> None:
    dmp = PeriodicDMP(learning_params(), goal=CENTRE, omega=OMEGA)
    t = np.arange(3 * PER) * DT
    _learn_and_record(dmp, t, *demo(t))
    dmp.set_mode([0, 1, 2], "repeat")
    w = dmp.weights.copy()
    ys = np.array([dmp.step(DT).copy() for _ in range(4 * PER)])
    assert np.array_equal(dmp.weights, w)
    assert np.abs(ys[3 * PER :] - ys[2 * PER : 3 * PER]).max() <= 1e-6


@settings(max_examples=30, deadline=None)
@given(
    n_dofs=st.integers(1, 3),
    n_kernels=st.integers(2, 40),
    width_factor=st.floats(0.5, 5.0),
    steps_per_period=st.integers(100, 500),
    omega=st.floats(0.5, 10.0),
    integrator=st.sampled_from(["euler", "exact"]),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_frozen_output_is_periodic(
    n_dofs: int,
    n_kernels: int,
    width_factor: float,
    steps_per_period: int,
    omega: float,
    integrator: str,
    seed: int,
) -> None:
    rng = np.random.default_rng(seed)
    params = learning_params(
        n_kernels=n_kernels,
        width_factor=width_factor,
        integrator=integrator,
    )
    dmp = PeriodicDMP(params, goal=rng.normal(size=n_dofs), omega=omega, phase=rng.uniform(0, 6))
    dmp.set_weights(rng.uniform(-2.0, 2.0, (n_dofs, n_kernels)))
    dmp.set_mode(range(n_dofs), "repeat")
    dt = 2 * math.pi / omega / steps_per_period
    ys = np.array([dmp.step(dt).copy() for _ in range(4 * steps_per_period)])
    last, before = ys[3 * steps_per_period :], ys[2 * steps_per_period : 3 * steps_per_period]
    assert np.abs(last - before).max() <= 1e-6


# ---------------------------------------------------------------------- save / load
def _drive(dmp: PeriodicDMP, k0: int, k1: int, afo: bool = False) -> np.ndarray:
    """Mixed modes, learning, external errors and coupling; returns y at every step."""
    t = np.arange(k0, k1 + 1) * DT
    y, yd, ydd = demo(t)
    out = np.empty((k1 - k0, 3))
    cpl = np.zeros(3)
    for i in range(k1 - k0):
        k = k0 + i
        if k == 700:
            dmp.set_mode(2, "adapt")
        if k == 1400:
            dmp.set_mode(0, "repeat")
        dmp.learn_from_reference(y[i], yd[i], ydd[i])
        dmp.update_from_error(np.array([0.0, 0.0, 0.3 * math.sin(0.01 * k)]))
        cpl[2] = 0.01 * math.cos(0.02 * k)
        signal = float(y[i, 0] - CENTRE[0]) if afo else None
        out[i] = dmp.step(DT, cpl, signal=signal)
    return out


@pytest.mark.parametrize("suffix", [".npz", ".json"])
@pytest.mark.parametrize("kind", ["constant", "afo", "exact-global"])
def test_save_load_continue_is_bit_identical(tmp_path: Path, suffix: str, kind: str) -> None:
    def make() -> PeriodicDMP:
        if kind == "afo":
            src = AdaptiveFrequencyOscillator(2.5, AFOParams(input_scale=0.12))
            return PeriodicDMP(learning_params(), CENTRE, 2.5, phase_source=src)
        if kind == "exact-global":
            p = learning_params(integrator="exact", learning_error="global", r=1.3)
            return PeriodicDMP(p, CENTRE, OMEGA, phase=0.4)
        return PeriodicDMP(learning_params(forgetting=0.999), CENTRE, OMEGA)

    afo = kind == "afo"
    ref = make()
    y_ref = _drive(ref, 0, 2000, afo)
    run = make()
    y_a = _drive(run, 0, 1100, afo)
    run.save(tmp_path / f"dmp{suffix}")
    del run
    resumed = PeriodicDMP.load(tmp_path / f"dmp{suffix}")
    y_b = _drive(resumed, 1100, 2000, afo)
    assert np.array_equal(np.vstack([y_a, y_b]), y_ref)
    assert np.array_equal(resumed.weights, ref.weights)
    assert np.array_equal(resumed.P, ref.P)
    assert np.array_equal(resumed.z, ref.z)
    assert (resumed.phase, resumed.period_index, resumed.omega) == (
        ref.phase,
        ref.period_index,
        ref.omega,
    )
    assert resumed.modes == ref.modes == ("repeat", "learn", "adapt")


def test_load_rejects_other_shapes(tmp_path: Path) -> None:
    dmp = PeriodicDMP(learning_params(), [0.0, 0.0], OMEGA)
    path = tmp_path / "s.json"
    dmp.save(path)
    text = path.read_text().replace('"n_kernels": 25', '"n_kernels": 26')
    path.write_text(text)
    with pytest.raises(StateFileError, match=r"weights has shape \(2, 25\), expected \(2, 26\)"):
        PeriodicDMP.load(path)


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


# ------------------------------------------------------------------ dynamics details
def test_coupling_term_enters_inside_omega() -> None:
    """A constant d in eq. (15) moves the equilibrium by d / (αz βz)."""
    dmp = PeriodicDMP(learning_params(), [0.0, 1.0], OMEGA)
    dmp.set_mode([0, 1], "repeat")
    for _ in range(3000):
        dmp.step(DT, coupling=np.array([1.6, -3.2]))
    np.testing.assert_allclose(dmp.y, [0.1, 0.8], atol=1e-9)
    np.testing.assert_allclose(dmp.yd, [0.0, 0.0], atol=1e-9)


def test_state_accessors() -> None:
    dmp = PeriodicDMP(learning_params(r=2.0), [0.1, 0.2], OMEGA, y0=[0.3, 0.4], phase=1.0)
    np.testing.assert_array_equal(dmp.y, [0.3, 0.4])
    assert dmp.phase == 1.0 and dmp.period_index == 0 and dmp.omega == OMEGA
    assert dmp.amplitude == 2.0
    np.testing.assert_array_equal(dmp.goal, [0.1, 0.2])
    with pytest.raises(ValueError, match="read-only"):
        dmp.y[0] = 1.0
    w = np.arange(50.0).reshape(2, 25)
    dmp.set_weights(w)
    g = dmp.activations()
    np.testing.assert_allclose(dmp.forcing(), 2.0 * (w @ g) / g.sum())
    dmp.amplitude = 1.0
    np.testing.assert_allclose(dmp.forcing(), (w @ g) / g.sum())
    for _ in range(10):
        dmp.step(DT)
    np.testing.assert_allclose(dmp.yd, OMEGA * dmp.z)
    assert isinstance(dmp.phase_source, ConstantPhase)
    assert "PeriodicDMP(n_dofs=2" in repr(dmp)


@pytest.mark.parametrize(
    "params",
    [
        learning_params(),  # the P floor never bites
        DMPParams(),  # the package default p_min = 0.05: the floor bites on every update
        DMPParams(r=1.7, p_max=3.0, forgetting=0.999, learning_error="global"),
    ],
    ids=["floor-idle", "default", "global"],
)
def test_hot_path_allocates_nothing(params: DMPParams) -> None:
    dmp = PeriodicDMP(params, CENTRE, OMEGA)
    dmp.set_mode(2, "adapt")
    y, yd, ydd = (np.ascontiguousarray(a[0]) for a in demo(np.zeros(1)))
    e = np.array([0.0, 0.0, 0.1])
    cpl = np.zeros(3)

    def tick() -> None:
        dmp.learn_from_reference(y, yd, ydd)
        dmp.update_from_error(e)
        dmp.update(y, yd, ydd, e)  # learning and adapted DOFs: the one-pass update
        dmp.step(DT, cpl)
        dmp.step(DT)

    def empty() -> None:
        pass

    def peak(fn: object) -> int:
        assert callable(fn)
        for _ in range(2000):
            fn()
        tracemalloc.start()
        fn()
        base, _ = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        for _ in range(500):
            fn()
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top - base

    # an array temporary would cost >= 100 bytes per call (header) and 600 for (3, 25)
    assert peak(tick) <= peak(empty) + 64


def _old_clipped(self: KernelRLS) -> bool:
    """``KernelRLS._clipped`` as it was before it became allocation-free (the reference)."""
    lam = self.lam
    maybe = False
    if self._track_floor:
        lo = self.lo
        lo_next = lo / (lam + self.r2 * lo)
        if lo_next < lo:
            lo = lo_next
        if lo < self.p_min:
            maybe = True
        self.lo = lo
    if lam != 1.0:
        self.hi /= lam
        if self.hi > self.p_max:
            maybe = True
    if not maybe:
        return False
    p = self.p
    lo, hi = float(p.min()), float(p.max())
    self.lo, self.hi = max(lo, self.p_min), min(hi, self.p_max)
    if lo >= self.p_min and hi <= self.p_max:
        return False
    np.maximum(p, self._p_min_full, out=p)
    np.minimum(p, self._p_max_full, out=p)
    return True


def _long_run(
    params: DMPParams,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[float, float, float, float]]]:
    """4000 ticks of learn + adapt + step with mode changes: (y per tick, w, P, and per tick
    the RLS's bound lo, min P, max P and its bound hi)."""
    dmp = PeriodicDMP(params, CENTRE, OMEGA, phase=0.3)
    n = 4000
    y, yd, ydd = demo(np.arange(n) * DT)
    out = np.empty((n, 3))
    bounds = []
    for k in range(n):
        if k == 1500:
            dmp.set_mode([1, 2], "adapt")
        if k == 3000:
            dmp.set_mode(1, "repeat")
        dmp.learn_from_reference(y[k], yd[k], ydd[k])
        dmp.update_from_error(np.array([0.0, 0.2 * math.sin(0.01 * k), 0.5 * math.cos(0.003 * k)]))
        out[k] = dmp.step(DT)
        bounds.append((dmp._rls.lo, float(dmp.P.min()), float(dmp.P.max()), dmp._rls.hi))
    return out, dmp.weights.copy(), dmp.P.copy(), bounds


@pytest.mark.parametrize(
    "params",
    [
        DMPParams(),
        DMPParams(r=1.7, p_max=3.0, forgetting=0.999),
        DMPParams(learning_error="global", integrator="exact", p_min=0.2),
        DMPParams(forgetting=1.0),
    ],
    ids=["default", "r-pmax", "global-exact", "lambda-1"],
)
def test_allocation_free_clipping_is_bit_identical(
    params: DMPParams, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The P floor and ceiling decide and clip exactly as the reductions p.min()/p.max() did."""
    new = _long_run(params)
    monkeypatch.setattr(KernelRLS, "_clipped", _old_clipped)
    old = _long_run(params)
    for a, b in zip(new[:3], old[:3], strict=True):
        assert np.array_equal(a, b)
    # the bounds always hold, which is what makes the lazy inspection exact
    assert all(lo <= p_lo and p_hi <= hi for lo, p_lo, p_hi, hi in new[3])
    assert new[2].min() == params.p_min  # the floor did bite


# ------------------------------------------------------------------ unknown period
def test_learns_a_demonstration_of_unknown_period_with_the_oscillator() -> None:
    afo = AdaptiveFrequencyOscillator(
        2 * math.pi * 0.4,
        AFOParams(coupling=5.0, learning_rate=0.5, n_harmonics=4, input_scale=0.12),
    )
    params = learning_params(learning_error="global")
    dmp = PeriodicDMP(params, CENTRE, None, phase_source=afo)
    n = round(40.0 / DT)
    t = np.arange(n + 1) * DT
    y, yd, ydd = demo(t)
    out = np.empty((n, 3))
    for k in range(n):
        dmp.learn_from_reference(y[k], yd[k], ydd[k])
        out[k] = dmp.step(DT, signal=float(y[k, 0] - CENTRE[0]))
    assert dmp.omega == pytest.approx(OMEGA, rel=1e-3)
    err = np.sqrt(np.mean((out[-PER:] - y[-PER:]) ** 2, axis=0)) / amplitude()
    assert np.all(err < 0.01), err


def test_params_choose_the_oscillator_and_a_saved_dmp_keeps_it(tmp_path: Path) -> None:
    """``phase_source = "afo"`` builds the oscillator of ``params.afo`` at the given Ω; the state
    file stores the oscillator itself (not the params' choice), so a loaded DMP continues it."""
    afo = AFOParams(coupling=2.0, learning_rate=1.0, n_harmonics=4, input_scale=0.12)
    params = learning_params(phase_source="afo", afo=afo)
    dmp = PeriodicDMP(params, CENTRE, 2.5)
    src = dmp.phase_source
    assert isinstance(src, AdaptiveFrequencyOscillator) and src.params == afo
    assert dmp.omega == 2.5
    assert isinstance(PeriodicDMP(learning_params(), CENTRE, 2.5).phase_source, ConstantPhase)
    t = np.arange(2 * PER) * DT
    y, _, _ = demo(t)
    for k in range(PER):
        dmp.step(DT, signal=float(y[k, 0] - CENTRE[0]))
    dmp.save(tmp_path / "afo.json")
    loaded = PeriodicDMP.load(tmp_path / "afo.json")
    assert isinstance(loaded.phase_source, AdaptiveFrequencyOscillator)
    for k in range(PER, 2 * PER):
        u = float(y[k, 0] - CENTRE[0])
        assert np.array_equal(dmp.step(DT, signal=u), loaded.step(DT, signal=u))
    assert (loaded.omega, loaded.phase) == (dmp.omega, dmp.phase)


# --------------------------------------------------------------------------- errors
def test_bad_inputs_raise_config_errors() -> None:
    p = learning_params()
    with pytest.raises(ConfigError, match=r"^omega must be > 0, got 0$"):
        PeriodicDMP(p, CENTRE, 0.0)
    with pytest.raises(ConfigError, match=r"^omega must be > 0, got -1$"):
        PeriodicDMP(p, CENTRE, -1.0)
    with pytest.raises(ConfigError, match=r"^goal must be a vector of at least one number"):
        PeriodicDMP(p, [], OMEGA)
    with pytest.raises(ConfigError, match=r"^y0 must have 3 elements, got 4$"):
        PeriodicDMP(p, CENTRE, OMEGA, y0=np.zeros(4))
    with pytest.raises(ConfigError, match=r"^params must be a DMPParams, got dict$"):
        PeriodicDMP({"n_dofs": 3}, CENTRE, OMEGA)  # type: ignore[arg-type]
    dmp = PeriodicDMP(p, CENTRE, OMEGA)
    z = np.zeros(3)
    with pytest.raises(ConfigError, match=r"^y_ref must have 3 elements, got 2$"):
        dmp.learn_from_reference(np.zeros(2), z, z)
    with pytest.raises(ConfigError, match=r"^ydd_ref must have 3 elements, got 1$"):
        dmp.learn_from_reference(z, z, [1.0])
    with pytest.raises(ConfigError, match=r"^yd_ref must be finite, got \[0.0, inf, 0.0\]$"):
        dmp.learn_from_reference(z, np.array([0.0, math.inf, 0.0]), z)
    with pytest.raises(ConfigError, match=r"^e must be finite, got \[nan, 0.0, 0.0\]$"):
        dmp.update_from_error(np.array([math.nan, 0.0, 0.0]))
    with pytest.raises(ConfigError, match=r"^e must be finite, got \[0.0, 0.0, inf\]$"):
        dmp.update_from_error([0.0, 0.0, math.inf])
    with pytest.raises(ConfigError, match=r"^e must have 3 elements, got 4$"):
        dmp.update_from_error(np.zeros(4))
    with pytest.raises(ConfigError, match=r"^coupling must have 3 elements, got 2$"):
        dmp.step(DT, coupling=np.zeros(2))
    with pytest.raises(ConfigError, match=r"^dt must be > 0, got 0$"):
        dmp.step(0.0)
    with pytest.raises(ConfigError, match=r"^dt must be finite, got nan$"):
        dmp.step(math.nan)
    with pytest.raises(ConfigError, match=r"^omega\*dt must be < 0.207107 for the euler "):
        dmp.step(0.1)
    with pytest.raises(ConfigError, match=r"^mode must be one of 'learn', 'adapt', 'repeat', "):
        dmp.set_mode(0, "frozen")
    with pytest.raises(ConfigError, match=r"^dof must be in \[0, 2\], got 3$"):
        dmp.set_mode([0, 3], "repeat")
    assert dmp.modes == ("learn", "learn", "learn")  # nothing changed
    with pytest.raises(ConfigError, match=r"^amplitude must be > 0, got 0$"):
        dmp.amplitude = 0.0
    with pytest.raises(ConfigError, match=r"^weights must have shape \(3, 25\), got \(3, 24\)$"):
        dmp.set_weights(np.zeros((3, 24)))
    with pytest.raises(ConfigError, match=r"^y_demo must have shape \(100, 3\), got \(100, 2\)$"):
        dmp.fit_batch(np.arange(100) * DT, np.zeros((100, 2)))
    with pytest.raises(ConfigError, match=r"^t must be uniformly spaced$"):
        dmp.fit_batch(np.r_[np.arange(99) * DT, 1.0], np.zeros((100, 3)))
    # an error in a DOF that is not adapting is still an error
    dmp.set_mode([0, 1, 2], "repeat")
    with pytest.raises(ConfigError, match=r"^e must be finite"):
        dmp.update_from_error(np.array([math.nan, 0.0, 0.0]))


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
