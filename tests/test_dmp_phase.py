"""Phase sources: eq. (5) with wrapping, and the adaptive frequency oscillator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.dmp import (
    AdaptiveFrequencyOscillator,
    AFOParams,
    ConstantPhase,
    phase_source_from_state,
)

TWO_PI = 2 * math.pi


def test_constant_phase_wraps_and_counts_periods() -> None:
    src = ConstantPhase(math.pi, phase=0.5)
    for _ in range(2500):  # 5 s at Ω = π: 2.5 periods
        src.step(0.002)
    assert src.period_index == 2
    assert src.phase == pytest.approx(0.5 + math.pi, abs=1e-9)
    assert 0.0 <= src.phase < TWO_PI
    assert src.phase_unwrapped == pytest.approx(0.5 + 5 * math.pi, abs=1e-9)


def test_large_and_negative_steps_keep_the_phase_wrapped() -> None:
    src = ConstantPhase(1.0, phase=-0.25)
    assert src.period_index == -1 and src.phase == pytest.approx(TWO_PI - 0.25)
    src.step(3 * TWO_PI)  # three periods in one step
    assert src.period_index == 2 and src.phase == pytest.approx(TWO_PI - 0.25)
    src.reset(7.0, omega=2.0)
    assert (src.period_index, src.omega) == (1, 2.0)
    assert src.phase == pytest.approx(7.0 - TWO_PI)


def test_omega_validation() -> None:
    with pytest.raises(ConfigError, match=r"^omega must be > 0, got 0$"):
        ConstantPhase(0.0)
    src = ConstantPhase(1.0)
    with pytest.raises(ConfigError, match=r"^omega must be > 0, got -2$"):
        src.omega = -2.0
    with pytest.raises(ConfigError, match=r"^phase must be finite, got nan$"):
        src.reset(math.nan)


@pytest.mark.parametrize("freq_hz", [0.3, 0.45, 0.7, 1.0, 1.5])
def test_oscillator_locks_to_a_sinusoid_of_unknown_frequency(freq_hz: float) -> None:
    """Within 1 % by t = 20 s (and staying there), from the same guess of 0.67 Hz."""
    afo = AdaptiveFrequencyOscillator(TWO_PI * 0.67, AFOParams(input_scale=0.12))
    dt = 0.002
    omega = TWO_PI * freq_hz
    worst_after_20s = 0.0
    for k in range(round(30.0 / dt)):
        t = k * dt
        afo.step(dt, 0.55 + 0.12 * math.sin(omega * t + 0.3))  # a stroke about x = 0.55 m
        if t >= 20.0:
            worst_after_20s = max(worst_after_20s, abs(afo.omega / omega - 1.0))
    assert worst_after_20s < 0.01
    # once locked, the phase advances with the input: one period of the input is 2π
    start = afo.phase_unwrapped
    n = round(1.0 / freq_hz / dt)
    for k in range(n):
        afo.step(dt, 0.55 + 0.12 * math.sin(omega * (30.0 + k * dt) + 0.3))
    assert afo.phase_unwrapped - start == pytest.approx(TWO_PI, rel=0.01)
    # and the series has learned the signal
    assert abs(afo.last_error) < 0.01


def test_oscillator_free_runs_without_input() -> None:
    afo = AdaptiveFrequencyOscillator(3.0)
    afo.step(0.01)
    assert afo.omega == 3.0 and afo.phase == pytest.approx(0.03)


def test_oscillator_validation() -> None:
    with pytest.raises(ConfigError, match=r"^coupling must be in \(0, 10000\], got 0$"):
        AFOParams(coupling=0.0)
    with pytest.raises(ConfigError, match=r"^learning_rate must be in \[0, 10000\], got -1$"):
        AFOParams(learning_rate=-1.0)
    with pytest.raises(ConfigError, match=r"^n_harmonics must be in \[1, 50\], got 51$"):
        AFOParams(n_harmonics=51)
    with pytest.raises(ConfigError, match=r"^n_harmonics must be in \[1, 50\], got 0$"):
        AFOParams(n_harmonics=0)
    with pytest.raises(ConfigError, match=r"^omega_max must be > omega_min \(2\), got 1$"):
        AFOParams(omega_min=2.0, omega_max=1.0)
    with pytest.raises(ConfigError, match=r"^omega must be in \[0.1, 10\] \(AFO bounds\), got 20$"):
        AdaptiveFrequencyOscillator(20.0, AFOParams(omega_min=0.1, omega_max=10.0))
    afo = AdaptiveFrequencyOscillator(1.0)
    with pytest.raises(ConfigError, match=r"^signal must be finite, got nan$"):
        afo.step(0.01, math.nan)


def _stroke(theta: np.ndarray) -> np.ndarray:
    """A two-harmonic stroke of amplitude about 1 (normalised)."""
    return np.sin(theta) + 0.12 * np.sin(2 * theta) - 0.08 * np.sin(3 * theta)


@pytest.mark.parametrize("frozen", [False, True])
def test_a_frozen_series_keeps_the_phase_offset_through_a_tempo_change(frozen: bool) -> None:
    """Learned at 2.4 s, then the input speeds up to 1.8 s: locked to its frozen series the
    oscillator returns to the same offset from the input's phase (a learning series absorbs part
    of the change and the offset moves by about 0.5 rad); both find the new frequency."""
    dt = 0.004
    afo = AdaptiveFrequencyOscillator(math.pi, AFOParams(2.0, 1.0, 4, omega_min=1.0))
    w1, w2 = TWO_PI / 2.4, TWO_PI / 1.8
    theta = 0.0

    def offset() -> float:
        return math.remainder(theta - afo.phase_unwrapped, TWO_PI)

    for _ in range(round(24.0 / dt)):  # 10 periods at 2.4 s
        afo.step(dt, float(_stroke(np.array(theta))))
        theta += w1 * dt
    assert afo.omega == pytest.approx(w1, rel=1e-3)
    before = offset()
    if frozen:
        afo.freeze_series()
        assert afo.params.learning_rate == 0.0
    alpha = afo.alpha.copy()
    for _ in range(round(27.0 / dt)):  # 15 periods at 1.8 s
        afo.step(dt, float(_stroke(np.array(theta))))
        theta += w2 * dt
    assert afo.omega == pytest.approx(w2, rel=1e-3)
    if frozen:
        assert abs(offset() - before) < 0.01
        assert np.array_equal(afo.alpha, alpha)  # the template did not change
    else:
        assert abs(offset() - before) > 0.3


def test_state_round_trip_is_exact() -> None:
    afo = AdaptiveFrequencyOscillator(4.0, AFOParams(n_harmonics=3, input_scale=0.5))
    for k in range(777):
        afo.step(0.002, 0.5 * math.sin(3.3 * k * 0.002) + 0.1 * math.cos(6.6 * k * 0.002))
    clone = phase_source_from_state(afo.get_state())
    assert isinstance(clone, AdaptiveFrequencyOscillator)
    for k in range(777, 1500):
        u = 0.5 * math.sin(3.3 * k * 0.002)
        afo.step(0.002, u)
        clone.step(0.002, u)
    assert (clone.phase, clone.omega, clone.period_index) == (
        afo.phase,
        afo.omega,
        afo.period_index,
    )
    assert np.array_equal(clone.alpha, afo.alpha) and np.array_equal(clone.beta, afo.beta)
    src = ConstantPhase(2.0, 1.0)
    assert phase_source_from_state(src.get_state()).get_state() == src.get_state()


def test_bad_state() -> None:
    with pytest.raises(ConfigError, match=r"^phase source kind must be one of 'constant', 'afo'"):
        phase_source_from_state({"kind": "hopf"})
    with pytest.raises(ConfigError, match=r"^phase source state lacks 'omega'$"):
        phase_source_from_state({"kind": "constant", "phase": 0.0, "period_index": 0})
    with pytest.raises(ConfigError, match=r"^phase must be in \[0, 2π\), got 7$"):
        phase_source_from_state({"kind": "constant", "phase": 7.0, "period_index": 0, "omega": 1})
