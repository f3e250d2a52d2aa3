"""Coaching laws, eqs. (18)–(19)."""

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.adaptation.base import Observation
from wiping.coaching.force import ForceCoaching, ForceCoachingGains, dead_zone
from wiping.coaching.gesture import RADIUS_M, GestureCoaching, GestureGains, gesture_error


def make_obs(force=(0.0, 0.0, 6.0), markers=None, tool=(0.0, 0.0, 0.0)) -> Observation:  # type: ignore[no-untyped-def]
    return Observation(
        t=0.0,
        dt=0.004,
        phase=0.0,
        omega=math.pi,
        force=np.array(force, dtype=float),
        force_ref=6.0,
        tool_pos=np.array(tool, dtype=float),
        markers=None if markers is None else np.array(markers, dtype=float),
    )


def test_dead_zone_is_continuous_and_odd() -> None:
    assert dead_zone(3.9, 4.0) == 0.0
    assert dead_zone(-3.9, 4.0) == 0.0
    assert dead_zone(5.0, 4.0) == pytest.approx(1.0)
    assert dead_zone(-5.0, 4.0) == pytest.approx(-1.0)
    assert dead_zone(4.0 + 1e-12, 4.0) == pytest.approx(0.0, abs=1e-9)


def test_force_coaching_ignores_friction_and_follows_a_push() -> None:
    law = ForceCoaching(ForceCoachingGains(kF=0.02, dead_zone_n=4.0))
    # friction-sized lateral force and the normal force: no learning
    assert law.step(make_obs(force=(1.8, 0.5, 6.0))).error == 0.0
    # a 10 N push in +x: e = kF * (10 - 4)
    assert law.step(make_obs(force=(10.0, 0.0, 6.0))).error == pytest.approx(0.12)
    assert law.step(make_obs(force=(-10.0, 0.0, 6.0))).error == pytest.approx(-0.12)


def test_gesture_error_is_zero_beyond_radius_and_continuous_there() -> None:
    assert gesture_error(0.2, up=True) == 0.0
    assert gesture_error(RADIUS_M + 1e-9, up=False) == 0.0
    for up in (True, False):
        assert gesture_error(RADIUS_M, up=up) == pytest.approx(0.0, abs=1e-15)
        assert abs(gesture_error(RADIUS_M - 1e-6, up=up)) < 1e-5
    # eq. (19) value at 5 cm
    assert gesture_error(0.05, up=True) == pytest.approx((0.001 / 0.0025 - 0.1) / 40)
    assert gesture_error(0.05, up=False) == pytest.approx(-(0.001 / 0.0025 - 0.1) / 40)


def test_gesture_error_saturates_at_small_distance() -> None:
    assert gesture_error(1e-6, up=True, p_min=0.01) == gesture_error(0.01, up=True, p_min=0.01)
    assert math.isfinite(gesture_error(0.0, up=True))


def test_gesture_law_uses_closest_marker_and_height_order() -> None:
    law = GestureCoaching(GestureGains(gain=1.0))
    markers = [[0.05, 0.0, 0.0], [0.05, 0.0, 0.02]]  # marker2 above marker1: negative branch
    step = law.step(make_obs(markers=markers))
    assert step.signal == pytest.approx(0.05)
    assert step.error == pytest.approx(gesture_error(0.05, up=False))
    with pytest.raises(ConfigError, match="gesture coaching needs two markers"):
        law.step(make_obs())


def test_bad_coaching_gains() -> None:
    with pytest.raises(ConfigError, match=r"^kF must be in \[0, 10\], got -1$"):
        ForceCoachingGains(kF=-1.0)
    with pytest.raises(ConfigError, match=r"^p_min must be in \(0, 0.1\), got 0.2$"):
        GestureGains(p_min=0.2)
    with pytest.raises(ConfigError, match=r"^axis must be a unit vector, got \[1.0, 1.0, 0.0\]$"):
        ForceCoaching(axis=(1.0, 1.0, 0.0))


def test_force_coaching_gives_its_dof_the_error_footprint() -> None:
    from wiping.dmp import DMPParams, PeriodicDMP

    dmp = PeriodicDMP(DMPParams(), goal=[0.0, 0.0, 0.0], omega=math.pi)
    law = ForceCoaching(ForceCoachingGains(spread_rad=0.25), dof=1, axis=(0.0, 1.0, 0.0))
    law.start(dmp)
    assert dmp.modes[1] == "adapt"
    dmp.update_from_error([0.0, 0.01, 0.0])
    # the footprint reaches kernels well away from φ = 0 (plain Γ would leave them at ~0)
    assert dmp.weights[1, 3] > 1e-5
    assert law.step(make_obs(force=(10.0, -9.0, 6.0))).error == pytest.approx(0.065 * -5.0)


def test_force_coaching_spread_is_checked() -> None:
    with pytest.raises(ConfigError, match=r"^spread_rad must be in \[0, 3\.14\], got 4$"):
        ForceCoachingGains(spread_rad=4.0)
