"""The closed loop's period count: the wraps of the DMP's phase, with a constant Ω and with the
adaptive frequency oscillator; a stalled phase is a divergence; a caller's target offset; the
model a run builds (with the geoms that only show when something watches)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import load_scenario
from wiping.app.experiment import run_method
from wiping.errors import DivergenceError
from wiping.runner import ClosedLoop, assemble, stages

TWO_PI = 2.0 * math.pi


def test_with_a_constant_omega_a_period_is_500_ticks() -> None:
    sc = load_scenario("flat_acquire", ["task.periods=2", "control.speed_governor=false"])
    r = run_method(sc, "velocity_resolved")
    s = r.series
    periods, counts = np.unique(s["period"], return_counts=True)
    assert list(periods) == [-2, -1, 0, 1, 2] and set(counts) == {500}
    assert np.all(s["phase_rate_scale"] == 1.0)
    assert list(s["weights_period"]) == [0, 1, 2]
    assert np.all(s["omega"] == math.pi) and np.all(s["omega_true"] == math.pi)
    # the DMP's own output at a tick is the target of the tick before, but in the demonstration
    adapt = np.nonzero(s["period"] >= 1)[0][1:]
    np.testing.assert_array_equal(s["dmp_pos"][adapt], s["target"][adapt - 1])
    assert not np.array_equal(s["dmp_pos"][1:1500, 0], s["target"][:1499, 0])


def test_with_the_oscillator_periods_are_the_turns_of_its_phase() -> None:
    sc = load_scenario("tempo_follow", ["task.periods=2", "task.demo_periods=3"])
    r = run_method(sc, "diff")
    assert r.status == "ok", r.reason
    s = r.series
    periods, counts = np.unique(s["period"], return_counts=True)
    assert list(periods) == [-2, -1, 0, 1, 2]
    assert sum(counts) > assemble(sc, "diff").n_ticks  # longer than nominal: the series grew
    assert all(c > 550 for c in counts[1:])  # 2.4 s demonstrated, not the nominal 2 s
    dt = s["t"][1] - s["t"][0]
    for k in periods[1:]:  # every period after the first starts at a wrap and ends before the next
        ph = s["phase"][s["period"] == k]
        step = s["omega"][s["period"] == k] * dt
        assert abs(math.remainder(ph[0], TWO_PI)) < step[0]  # within a tick of the wrap
        assert 0.0 < math.remainder(-ph[-1], TWO_PI) < 1.5 * step[-1]
    assert list(s["weights_period"]) == [0, 1, 2]
    # the oscillator starts at the nominal Ω and ends near the demonstrated one
    assert s["omega"][0] == pytest.approx(math.pi)
    assert s["omega"][-1] == pytest.approx(TWO_PI / 2.4, rel=0.01)


def test_a_stalled_phase_is_a_divergence() -> None:
    governed = ClosedLoop(assemble(load_scenario("tempo_follow"), "diff"))
    # the governor may run the phase at a tenth of the slowest Ω the oscillator allows
    assert governed.max_period_ticks == 2 * math.ceil(TWO_PI / (0.15708 * 0.004))
    sc = load_scenario("tempo_follow", ["control.speed_governor=false"])
    loop = ClosedLoop(assemble(sc, "diff"))
    assert loop.max_period_ticks == 2 * math.ceil(TWO_PI / (1.5708 * 0.004))
    loop.period()
    loop.tick_index = loop.max_period_ticks + 1
    with pytest.raises(DivergenceError) as exc:
        loop.check_stall()
    assert exc.value.reason == "the DMP's phase stalled: period -7 lasted more than 8 s"


def test_a_target_offset_moves_the_target_and_its_rate_the_velocity() -> None:
    # the offset's 1 cm step in one tick moves the elbow past its rating: the monitor would stop
    # the cell and the governor slow the phase, neither of which this arithmetic is about
    off = ["control.joint_speed_stop=false", "control.speed_governor=false"]
    parts = assemble(load_scenario("tilted_compare", ["task.periods=1", *off]), "diff")
    loop = ClosedLoop(parts)
    stages.settle(parts)
    stages.warm_up(parts)
    stages.start_adaptation(loop)
    assert loop.target_offset == 0.0
    loop.target_offset = 0.01
    stages.tick(loop)
    dmp, s = parts.dmp, loop.series
    up = loop.obs.direction
    np.testing.assert_array_equal(loop.target, dmp.y + 0.01 * up)
    np.testing.assert_allclose(loop.target_vel, dmp.yd + 0.01 / loop.dt * up, rtol=1e-12)
    for _ in range(2):
        stages.tick(loop)
    np.testing.assert_array_equal(loop.target, dmp.y + 0.01 * up)
    np.testing.assert_array_equal(loop.target_vel, dmp.yd)  # a constant offset: the DMP's
    np.testing.assert_array_equal(s.data["target"][s.n - 1], loop.target)  # recorded as commanded
    assert not stages.adaptation_done(loop)


def test_a_run_keeps_the_visual_geoms_only_when_something_watches() -> None:
    """Without an ``on_tick`` the cell's model has no geoms that only show; with one it has
    them (a tap renders), unless ``visual=False``; the series are the same to the bit."""
    sc = load_scenario("flat_acquire", ["task.periods=1", "task.demo_periods=1"])
    assert assemble(sc, "diff").cell.visual
    assert not assemble(sc, "diff", visual=False).cell.visual
    seen: list[bool] = []
    watched = run_method(sc, "diff", on_tick=lambda cell, t: seen.append(cell.visual))
    assert set(seen) == {True}
    seen.clear()
    lean = run_method(sc, "diff", on_tick=lambda cell, t: seen.append(cell.visual), visual=False)
    assert set(seen) == {False}
    plain = run_method(sc, "diff")
    for key in ("force_true", "force_meas", "tool_pos", "target", "weights"):
        assert np.array_equal(watched.series[key], lean.series[key]), key
        assert np.array_equal(plain.series[key], lean.series[key]), key
