"""The person's tempo: the schema section, the lead's phase ramp, and the true frequency."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.person.demonstration import Demonstration
from wiping.person.tempo import PersonTempo, TempoParams

TWO_PI = 2.0 * math.pi


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"demo_period_s": 0.1}, "demo_period_s must be in [0.2, 20], got 0.1"),
        ({"lead_period_s": 25.0}, "lead_period_s must be in [0.2, 20], got 25"),
        ({"lead_first_period": 0}, "lead_first_period must be in [1, 10000], got 0"),
        ({"lead_periods": 0}, "lead_periods must be in [1, 10000], got 0"),
        ({"ramp_s": -0.5}, "ramp_s must be in [0, 20], got -0.5"),
    ],
)
def test_validation_messages(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as info:
        TempoParams(**kwargs)  # type: ignore[arg-type]
    assert str(info.value) == message


def test_defaults_change_nothing() -> None:
    p = TempoParams()
    assert not p.active and not p.leads
    person = PersonTempo(p, Demonstration(period_s=2.0))
    assert not any(person.leads(k) for k in range(1, 100))
    assert person.omega_true(12.3) == math.pi


def test_the_person_joins_in_step_and_ramps_to_the_new_tempo() -> None:
    demo = Demonstration(period_s=2.4)
    p = TempoParams(demo_period_s=2.4, lead_period_s=1.8, lead_first_period=3, lead_periods=4)
    person = PersonTempo(p, demo)
    assert [k for k in range(1, 10) if person.leads(k)] == [3, 4, 5, 6]
    wd, wl = TWO_PI / 2.4, TWO_PI / 1.8
    # the demonstration ends at t = 10 s with the DMP 0.7 rad behind the person
    person.end_demonstration(10.0, wd * 10.0 - 0.7)
    assert person.offset == pytest.approx(0.7)
    assert person.omega_true(15.0) == wd  # still the demonstrated tempo
    robot = 40.0  # the DMP's unwrapped phase when the person takes the tool at t0 = 20 s
    pos, vel, acc = person.hand(20.0, robot)
    want = demo.at_phase(robot + 0.7, wd, (wl - wd) / 0.5)
    for a, b in zip((pos, vel, acc), want, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    # frequency: a linear ramp over ramp_s, then the lead's, kept after the lead
    assert person.omega_true(20.25) == pytest.approx(0.5 * (wd + wl))
    assert person.omega_true(20.5) == pytest.approx(wl)
    assert person.omega_true(99.0) == wl
    # the hand's velocity is the derivative of its position (through the ramp and after it)
    t = 20.0 + np.arange(0.0, 1.5, 1e-4)
    x = np.array([person.hand(float(ti), 0.0)[0][0] for ti in t])
    v = np.array([person.hand(float(ti), 0.0)[1][0] for ti in t])
    np.testing.assert_allclose(np.gradient(x, 1e-4)[2:-2], v[2:-2], atol=1e-5)
    # after the ramp the hand repeats itself every lead period
    for ti in (20.6, 21.3, 23.0):
        np.testing.assert_allclose(
            person.hand(ti, 0.0)[0], person.hand(ti + 1.8, 0.0)[0], atol=1e-12
        )


def test_without_a_ramp_the_tempo_steps() -> None:
    person = PersonTempo(TempoParams(lead_period_s=1.0, ramp_s=0.0), Demonstration(period_s=2.0))
    person.hand(5.0, 0.0)
    assert person.omega_true(5.0) == TWO_PI
