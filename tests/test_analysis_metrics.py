"""Metrics on synthetic time series with known answers."""

import math

import numpy as np
import pytest

from wiping.analysis import metrics


def test_force_rms_per_period_and_periods_to_1n() -> None:
    period = np.repeat([0, 1, 2, 3], 100)
    force = np.concatenate(
        [np.zeros(100), 6 + 2 * np.ones(100), 6 + np.ones(100), 6.5 * np.ones(100)]
    )
    rms = metrics.force_rms_per_period(period, force, np.full(400, 6.0))
    assert rms == pytest.approx([2.0, 1.0, 0.5])
    assert metrics.periods_to(rms, 1.0) == 3
    assert metrics.periods_to([2.0, 3.0], 1.0) is None


def test_contact_fraction_counts_from_first_contact() -> None:
    period = np.ones(10, dtype=int)
    force = np.array([0, 0, 5, 5, 0, 5, 5, 5, 5, 5], dtype=float)
    assert metrics.contact_fraction(period, force) == pytest.approx(7 / 8)


def test_hysteresis_of_a_lagging_force() -> None:
    phi = np.linspace(0, 2 * math.pi, 2000, endpoint=False)
    x = 0.55 + 0.12 * np.sin(phi)
    xd = np.cos(phi)
    force = 6.0 + np.sign(xd) * 1.5  # up-slope 7.5 N, down 4.5 N
    h = metrics.hysteresis(x, xd, force, center=0.55, half_stroke=0.12)
    assert h == pytest.approx(3.0)
    assert metrics.hysteresis(x, xd, np.full_like(x, 6.0), center=0.55, half_stroke=0.12) == 0.0


def test_path_change_localised_bump() -> None:
    phi = np.linspace(0, 2 * math.pi, 7200, endpoint=False)
    before = metrics.path_by_phase(phi, np.sin(phi))
    bump = 0.04 * np.exp(-0.5 * ((phi - 1.5) / 0.2) ** 2)
    after = metrics.path_by_phase(phi, np.sin(phi) + bump)
    ch = metrics.path_change(before, after, window=0.8)
    assert ch.largest_m == pytest.approx(0.04, rel=0.02)
    assert ch.phase_rad == pytest.approx(1.5, abs=0.05)
    assert ch.share_outside < 0.01
    assert metrics.drift_per_period([before, after]) == [pytest.approx(ch.largest_m)]


def test_omega_error_and_its_maximum_per_period() -> None:
    period = np.array([-1, -1, 0, 0, 1, 1, 1])
    omega = np.array([2.0, 2.2, 2.0, 2.0, 3.0, 3.3, 2.97])
    err = metrics.omega_error_pct(omega, np.full(7, 2.0) * np.array([1, 1, 1, 1, 1.5, 1.5, 1.5]))
    np.testing.assert_allclose(err, [0, 10, 0, 0, 0, 10, 1])
    assert metrics.max_per_period(period, err, range(-1, 2)) == pytest.approx([10, 0, 10])
    assert metrics.max_per_period(period, err, range(2, 4)) == []


def test_lock_time_is_when_the_error_stays_below() -> None:
    t = np.arange(10) * 0.5 + 3.0
    err = np.array([9, 5, 0.5, 2, 0.9, 0.8, 0.7, 0.1, 0.2, 0.3])
    assert metrics.lock_time(t, err, 1.0) == pytest.approx(2.0)  # from the 5th sample on
    assert metrics.lock_time(t, err, 10.0) == 0.0
    assert metrics.lock_time(t, np.append(err[:-1], 1.5), 1.0) is None
    assert metrics.lock_time(t[:0], err[:0], 1.0) is None


def test_shape_error_frees_the_phase_origin() -> None:
    def ref(theta: np.ndarray) -> np.ndarray:
        return 0.55 + 0.1 * (np.sin(theta) + 0.12 * np.sin(2 * theta))

    phase = np.sort(np.random.default_rng(0).uniform(0, 2 * math.pi, 600))
    shifted = ref(phase + 1.2345)
    assert metrics.shape_error(phase, shifted, ref) < 1e-7
    # a bump of 3 mm at one place is what remains, whatever the shift (the RMS-best alignment
    # leans a little into the bump: never more than the bump)
    bump = 0.003 * np.exp(-(((phase - 2.0) / 0.2) ** 2))
    assert 0.0027 < metrics.shape_error(phase, shifted + bump, ref) <= 0.003
    # a smaller stroke (98 %) is 2 % of the amplitude off at the ends
    smaller = 0.55 + 0.98 * (shifted - 0.55)
    assert metrics.shape_error(phase, smaller, ref) == pytest.approx(0.02 * 0.1076, rel=0.05)


def test_tempo_metrics_of_a_run_that_stopped_in_the_demonstration() -> None:
    from wiping import load_scenario

    n = 50
    phase = np.linspace(0.0, 1.0, n)
    series = {
        "t": np.arange(n) * 0.004,
        "period": np.full(n, -7),
        "phase": phase,
        "omega": np.full(n, math.pi),
        "omega_true": np.full(n, 2 * math.pi / 2.4),
        "dmp_pos": np.zeros((n, 3)) + 0.55,
    }
    m = metrics.tempo_metrics(load_scenario("tempo_follow"), series)
    assert m["omega_error_pct_per_demo_period"] == [pytest.approx(20.0)]
    assert m["omega_lock_1pct_demo_periods"] is None and m["omega_lock_2pct_lead_periods"] is None
    assert m["omega_error_pct_per_period"] == m["shape_error_m_per_period"] == []
    assert len(m["shape_error_m_per_demo_period"]) == 1


def test_torque_saturation_fraction_is_the_share_of_saturated_physics_steps() -> None:
    """Every recorded tick counts (demonstration and adaptation), each with as many physics
    steps: one tick with all 4 steps saturated and one with 1 of 4, in 10 ticks, is 1.25/10."""
    from wiping import load_scenario
    from wiping.runner.result import SERIES_1D, SERIES_3D

    n = 10
    series = {k: np.zeros((n, 3)) for k in SERIES_3D}
    series.update({k: np.zeros(n) for k in SERIES_1D})
    series["period"] = np.array([0, 0, 0, 0, 0, 1, 1, 1, 1, 1])
    series["force_ref"][:] = 10.0
    series["torque_saturated"][[2, 7]] = [1.0, 0.25]
    m = metrics.run_metrics(load_scenario("flat_acquire"), series)
    assert m["torque_saturation_fraction"] == pytest.approx(0.125)
    series["torque_saturated"][:] = 0.0
    assert (
        metrics.run_metrics(load_scenario("flat_acquire"), series)["torque_saturation_fraction"]
        == 0.0
    )
