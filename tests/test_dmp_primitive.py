"""PeriodicDMP as a whole: save/load/continue, accessors, the allocation-free hot path, the
oscillator as phase source, errors.

The demonstration (``dmp_demo``): 3 DOFs, each with two harmonics, T = 2 s (Ω = π), the x stroke
±0.12 m about x = 0.55 m, sampled at 500 Hz.
"""

from __future__ import annotations

import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from dmp_demo import CENTRE, DT, OMEGA, PER, amplitude, demo, learning_params

from wiping import ConfigError, StateFileError
from wiping.dmp import (
    AdaptiveFrequencyOscillator,
    AFOParams,
    ConstantPhase,
    DMPParams,
    PeriodicDMP,
)
from wiping.dmp.rls import KernelRLS


def test_demonstration_is_as_specified() -> None:
    y, yd, ydd = demo(np.arange(PER + 1) * DT)
    assert amplitude()[0] == pytest.approx(0.12, rel=1e-5)  # stroke ±0.12 m (sampled)
    np.testing.assert_allclose(y[0], y[-1], atol=1e-12)  # T = 2 s
    # derivatives consistent
    np.testing.assert_allclose(np.gradient(y, DT, axis=0)[1:-1], yd[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(yd, DT, axis=0)[1:-1], ydd[1:-1], atol=1e-3)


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


# ------------------------------------------------------------------ dynamics details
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


def learned_dmp() -> PeriodicDMP:
    """A DMP that learned five periods of the demonstration."""
    dmp = PeriodicDMP(learning_params(), CENTRE, OMEGA)
    t = np.arange(5 * PER) * DT
    y, yd, ydd = demo(t)
    for k in range(t.size):
        dmp.learn_from_reference(y[k], yd[k], ydd[k])
        dmp.step(DT)
    dmp.set_mode(range(3), "repeat")
    return dmp


def test_a_slower_rate_draws_the_same_path_in_phase() -> None:
    """Temporal coupling: at rate s the phase and the state advance by s Ω dt a step, so 2k steps
    at s = ½ reach the phase and (to the held forcing term's O(dt)) the state of k steps at 1;
    Ω is not changed."""
    fast, slow = learned_dmp(), learned_dmp()
    for _ in range(PER // 2):
        fast.step(DT)
        slow.step(DT, rate=0.5)
        slow.step(DT, rate=0.5)
    assert slow.phase_unwrapped == pytest.approx(fast.phase_unwrapped, abs=1e-9)
    assert slow.omega == fast.omega == OMEGA
    np.testing.assert_allclose(slow.y, fast.y, atol=1e-4)  # m; the stroke is ±0.12 m
    np.testing.assert_allclose(slow.z, fast.z, atol=2e-4)  # m/rad (z peaks at 0.06)


def test_a_learned_reference_at_a_slower_rate_is_the_same_path_in_phase() -> None:
    """``update(..., rate=s)`` converts a reference given in time at s Ω into phase (eq. (6) with
    s Ω): learning the demonstration executed at half speed gives the weights of learning it at
    full speed."""
    params = learning_params()
    full, half = PeriodicDMP(params, CENTRE, OMEGA), PeriodicDMP(params, CENTRE, OMEGA)
    zero = np.zeros(3)
    t = np.arange(3 * PER) * DT
    y, yd, ydd = demo(t)
    for k in range(t.size):
        full.update(y[k], yd[k], ydd[k], zero)
        full.step(DT)
    t2 = np.arange(6 * PER) * DT / 2.0  # the same phases at half the rate, sampled twice as often
    y2, yd2, ydd2 = demo(t2)
    for k in range(t2.size):
        half.update(y2[k], 0.5 * yd2[k], 0.25 * ydd2[k], zero, rate=0.5)
        half.step(DT, rate=0.5)
    scale = np.max(np.abs(full.weights))
    np.testing.assert_allclose(half.weights, full.weights, atol=0.02 * scale)  # 0.28 at rate 1


def test_a_rate_outside_0_1_or_with_a_signal_is_refused() -> None:
    dmp = PeriodicDMP(learning_params(), CENTRE, OMEGA)
    for bad in (0.0, 1.5, -0.2):
        with pytest.raises(ConfigError) as exc:
            dmp.step(DT, rate=bad)
        assert str(exc.value) == f"rate must be in (0, 1], got {bad!r}"
    with pytest.raises(ConfigError) as exc:
        dmp.step(DT, signal=0.1, rate=0.5)
    assert str(exc.value) == "rate must be 1 when the phase source follows a signal"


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
