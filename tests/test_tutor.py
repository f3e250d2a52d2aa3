"""The simulated tutor's pushes and markers."""

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.person.tutor import MarkerHold, Push, Tutor


def test_push_is_a_raised_cosine_in_phase_in_its_period_only() -> None:
    p = Push(period=3, phase_rad=math.pi / 2, peak_n=10.0, duration_s=0.4)
    w = math.pi
    assert p.magnitude(3, math.pi / 2, w) == pytest.approx(10.0)
    assert p.magnitude(2, math.pi / 2, w) == 0.0
    half = w * 0.4 / 2  # half-width in phase
    assert p.magnitude(3, math.pi / 2 + half * 1.01, w) == 0.0
    assert p.magnitude(3, math.pi / 2 + half / 2, w) == pytest.approx(5.0)


def test_tutor_sums_pushes_along_their_direction() -> None:
    t = Tutor(pushes=(Push(period=1, direction=(0.0, 1.0, 0.0)), Push(period=2)))
    out = np.zeros(3)
    t.push_force(1, math.pi / 2, math.pi, out)
    np.testing.assert_allclose(out, [0.0, 12.0, 0.0])
    assert t.pushed_periods == (1, 2)


def test_marker_hold_orders_heights_and_parks() -> None:
    m = MarkerHold(position=(0.7, 0.0, 0.1), first_period=2, last_period=3, up=False)
    pos = m.positions(2)
    assert pos[0, 2] < pos[1, 2]
    assert np.linalg.norm(m.positions(5)[0] - (0.7, 0.0, 0.1)) > 0.5
    up = MarkerHold(position=(0.7, 0.0, 0.1), first_period=2, last_period=3, up=True)
    assert up.positions(3)[0, 2] > up.positions(3)[1, 2]


def test_bad_push() -> None:
    with pytest.raises(ConfigError, match=r"^period must be >= 1, got 0$"):
        Push(period=0)
    with pytest.raises(
        ConfigError, match=r"^direction must be a unit vector, got \[1.0, 1.0, 0.0\]$"
    ):
        Push(period=1, direction=(1.0, 1.0, 0.0))
