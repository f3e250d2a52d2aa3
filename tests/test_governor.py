"""The tempo governor (wiping.control.governor): the required joint speed of eq. (G1), the phase
table and its schedule (G2)–(G3), the measured correction (G4), and its settings."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wiping
from wiping.app.experiment import run_method
from wiping.control.governor import (
    MIN_SCALE,
    GovernorParams,
    TempoGovernor,
    required_ratio,
)
from wiping.errors import ConfigError

TWO_PI = 2.0 * math.pi


def test_the_required_ratio_is_the_least_norm_joint_speed_against_the_ratings() -> None:
    rng = np.random.default_rng(3)
    jac = rng.normal(size=(6, 7))
    xi = rng.normal(size=6)
    qd_max = np.linspace(1.0, 2.0, 7)
    qd = np.linalg.pinv(jac) @ xi  # the least-norm solution of J q̇ = ξ
    want = float(np.max(np.abs(qd) / qd_max)) * 2.5
    # μ = 1e-3 of the damping moves it by about μ² / σ_min² here
    assert required_ratio(jac, xi, 2.5, 1.0 / qd_max) == pytest.approx(want, rel=1e-4)


def test_a_path_within_the_margin_runs_at_the_nominal_rate() -> None:
    g = TempoGovernor(GovernorParams())
    for phase in np.linspace(0.0, 2 * TWO_PI, 600):
        g.observe(float(phase), 0.9)
        assert g.scale(float(phase)) == 1.0


def demanding_turn(g: TempoGovernor, n: int = 2000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two turns of a path that asks for 2.5 times the margin around φ = π, 0.5 rad wide; the
    schedule of the second turn against what (G2) requires there."""
    phases = np.linspace(0.0, 2 * TWO_PI, n, endpoint=False)
    ratio = np.where(np.abs(np.mod(phases, TWO_PI) - math.pi) < 0.25, 2.5 * 0.95, 0.5)
    s = np.empty(n)
    for i, (phase, rho) in enumerate(zip(phases, ratio, strict=True)):
        g.observe(float(phase), float(rho))
        s[i] = g.scale(float(phase))
    second = phases >= TWO_PI
    return phases[second], s[second], np.minimum(1.0, 0.95 / ratio[second])


def test_the_schedule_stays_below_what_the_path_requires_and_is_continuous() -> None:
    g = TempoGovernor(GovernorParams(window_rad=0.3))
    phases, s, required = demanding_turn(g)
    assert np.all(s <= required + 1e-12)
    assert s.min() == pytest.approx(0.4)
    # it starts to slow ahead of the turn and recovers after it: 1 well away from it
    far = np.abs(np.mod(phases, TWO_PI) - math.pi) > 0.25 + 4 * 0.3 + 0.05
    assert np.all(s[far] == 1.0)
    ahead = np.mod(phases, TWO_PI) < math.pi - 0.25
    assert np.any(s[ahead] < 0.5)  # well slowed before the demand begins
    # C¹: the slope per radian stays below 1 / (2w) and changes little from sample to sample
    dphi = phases[1] - phases[0]
    slope = np.diff(s) / dphi
    assert np.max(np.abs(slope)) <= 1.0 / (2 * 0.3) * 1.1
    assert np.max(np.abs(np.diff(slope))) < 0.1 * np.max(np.abs(slope))


def test_a_demand_not_in_the_table_is_met_at_once() -> None:
    g = TempoGovernor(GovernorParams())
    g.observe(1.0, 0.95 / 0.3)
    assert g.scale(1.0) == pytest.approx(0.3)
    g.observe(1.0, 100.0)
    assert g.scale(1.0) == MIN_SCALE


def test_the_measured_joint_speed_corrects_the_model() -> None:
    """(G4): measured at 1.2 of the rating while running at 0.8, the bin needs 0.8 · 0.95 / 1.2."""
    g = TempoGovernor(GovernorParams())
    g.observe(2.0, 0.5, actual=1.2, rate=0.8)
    assert g.table[g.bin(2.0)] == pytest.approx(0.8 * 0.95 / 1.2)
    g.observe(2.0, 0.5, actual=0.7, rate=0.8)  # below the margin at that rate: the model's 1
    assert g.table[g.bin(2.0)] == 1.0


def test_the_model_is_asked_once_per_bin_the_measurement_every_tick() -> None:
    """Entering a bin overwrites it with the model's s_req; within it the measured correction
    only lowers it."""
    g = TempoGovernor(GovernorParams(bins=16))  # bins of 0.39 rad
    assert g.due(0.1)
    g.observe(0.1, 0.5)
    assert not g.due(0.2)
    g.observe(0.2, None, actual=1.9, rate=1.0)  # 0.95 / 1.9
    g.observe(0.3, None, actual=0.2, rate=1.0)  # slower now: the bin keeps the lower value
    assert g.table[0] == pytest.approx(0.5)
    assert g.scale(0.3) == pytest.approx(0.5)
    assert g.due(0.4)
    g.observe(0.4, 0.5)
    assert g.table[1] == 1.0


def test_a_joint_speeding_up_toward_its_rating_is_braked_before_it_gets_there() -> None:
    """(G5): measured at 0.7, 0.8 then 0.9 (two rises of 0.1 a tick), the next three ticks would
    take it to 1.2: this tick runs at 0.95 / 1.2 of the rate; the table keeps the model's value;
    a steady 0.9 and a one-tick spike do not brake."""
    g = TempoGovernor(GovernorParams(bins=16))
    for actual in (0.7, 0.8):
        g.observe(0.1, 0.5 if actual == 0.7 else None, actual=actual)
        assert g.scale(0.1) == 1.0
    g.observe(0.11, None, actual=0.9)
    assert g.scale(0.11) == pytest.approx(0.95 / 1.2)
    assert g.table[0] == 1.0
    g.observe(0.12, None, actual=0.9)
    assert g.scale(0.12) == 1.0
    g.observe(0.13, None, actual=0.94)  # a spike after a steady tick
    assert g.scale(0.13) == 1.0


def test_bins_wrap_with_the_phase() -> None:
    g = TempoGovernor(GovernorParams(bins=16))
    assert g.bin(0.0) == g.bin(TWO_PI) == 0
    assert g.bin(-1e-9) == 15
    assert g.bin(TWO_PI + 0.5) == g.bin(0.5) == 1


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"margin": 0.0}, "speed_margin must be in (0, 1], got 0"),
        ({"margin": 1.2}, "speed_margin must be in (0, 1], got 1.2"),
        ({"window_rad": 0.0}, "speed_window_rad must be in [0.01, 1], got 0"),
        ({"bins": 8}, "speed_bins must be in [16, 4096], got 8"),
    ],
)
def test_bad_settings_are_one_line_errors(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        GovernorParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


# --- in a run --------------------------------------------------------------------------------


def test_the_governor_keeps_the_stroke_the_monitor_stops_within_the_ratings() -> None:
    """``cylinder_surface`` at T = 2 s, the run the joint-speed monitor stops without the governor
    (test_divergence.py): with it (the default) it completes, no physics step over a rating, the
    phase slowed where the elbow needs it and the stroke as long as commanded."""
    sc = wiping.load_scenario("cylinder_surface", ["task.periods=2", "methods=['diff']"])
    r = run_method(sc, "diff")
    assert (r.status, r.reason) == ("ok", None)
    m = r.metrics
    assert max(m["joint_speed_peak_per_period"]) <= 1.0
    s = r.series["phase_rate_scale"]
    assert 0.4 < s.min() < 0.8 and s.max() == 1.0
    assert all(e > 2.0 for e in m["effective_period_s_per_period"])
    assert m["nominal_period_s_per_period"] == pytest.approx([2.0, 2.0])
    for tool, commanded in zip(
        m["stroke_extent_m_per_period"], m["commanded_extent_m_per_period"], strict=True
    ):
        assert tool == pytest.approx(commanded, rel=0.03)


def test_the_nominal_flat_cell_keeps_its_period() -> None:
    """The paper's cell is the paper's: on ``flat_acquire`` (the iiwa 14's elbow at 0.97 of its
    rating) the governor stretches no period by more than 2 %."""
    r = run_method(wiping.load_scenario("flat_acquire", ["task.periods=3"]), "velocity_resolved")
    assert r.status == "ok", r.reason
    for period in r.metrics["effective_period_s_per_period"]:
        assert period == pytest.approx(2.0, rel=0.02)
