"""The 2-D wiping patterns: shapes, exact derivatives, one shared phase, and the run hook."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.config.load import load_scenario
from wiping.person.demonstration import Demonstration
from wiping.person.patterns import PatternDemonstration, harmonics, pattern_path
from wiping.runner.assembly import make_demonstration

KINDS = ("ellipse", "figure8", "lissajous")


def pattern(kind: str, **kw: object) -> PatternDemonstration:
    args: dict = {"period_s": 4.0, "stroke_m": 0.12, "center": (0.55, 0.0), "kind": kind}
    args.update(kw)
    return PatternDemonstration(**args, width_m=0.08)


@pytest.mark.parametrize("kind", KINDS)
def test_the_pattern_spans_its_rectangle_and_closes(kind: str) -> None:
    d = pattern(kind)
    p = d.path(20000)
    assert p[:, 0].max() == pytest.approx(0.55 + 0.12, abs=1e-6)
    assert p[:, 0].min() == pytest.approx(0.55 - 0.12, abs=1e-6)
    assert p[:, 1].max() == pytest.approx(0.08, abs=1e-6)
    assert p[:, 1].min() == pytest.approx(-0.08, abs=1e-6)
    a, _, _ = d.sample(np.array([0.0, d.period_s]))
    np.testing.assert_allclose(a[0], a[1], atol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_velocity_and_acceleration_are_the_derivatives(kind: str) -> None:
    d = pattern(kind)
    t, h = np.linspace(0.0, 4.0, 50), 1e-5
    p0, v0, a0 = d.sample(t)
    p1, v1, _ = d.sample(t + h)
    pm, vm, _ = d.sample(t - h)
    np.testing.assert_allclose(v0, (p1 - pm) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(a0, (v1 - vm) / (2 * h), atol=1e-5)
    assert np.all(p0[:, 2] == 0.0)


def test_at_phase_follows_a_changing_tempo_by_the_chain_rule() -> None:
    d = pattern("lissajous")
    th, w, acc = 1.3, 2.0, 0.7
    pos, vel, a = d.at_phase(th, w, acc)
    h = 1e-5
    p_plus = d.at_phase(th + w * h + 0.5 * acc * h * h, w + acc * h)[0]
    p_minus = d.at_phase(th - w * h + 0.5 * acc * h * h, w - acc * h)[0]
    np.testing.assert_allclose(vel, (p_plus - p_minus) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(a, (p_plus - 2 * pos + p_minus) / (h * h), atol=1e-3)
    assert d.nominal_x(np.array(th)) == pytest.approx(pos[0])


def test_the_lissajous_path_does_not_fold_back_on_itself() -> None:
    """With β = π / (2a) the second half period is a new track (with β = 0 and a, b of different
    parity it would retrace the first half)."""
    d = pattern("lissajous", ratio=(5, 4))
    p = d.path(8000)
    first, second = p[:4000], p[4000:][::-1]
    assert np.max(np.linalg.norm(first - second, axis=1)) > 0.05
    assert harmonics("lissajous", (5, 4))[3] == pytest.approx(math.pi / 10)


def test_the_line_is_the_stroke_and_its_path_is_sampled() -> None:
    demo = Demonstration(period_s=2.0)
    path = pattern_path(demo, 100)
    np.testing.assert_allclose(path[0], demo.sample(0.0)[0][:2])
    assert path.shape == (100, 2)


def test_the_scenario_makes_the_pattern_and_checks_it() -> None:
    sc = load_scenario("flat_acquire", ["task.pattern=lissajous", "task.ratio=[3, 2]"])
    demo = make_demonstration(sc)
    assert isinstance(demo, PatternDemonstration)
    assert (demo.kind, demo.ratio, demo.width_m) == ("lissajous", (3, 2), 0.05)
    assert not isinstance(make_demonstration(load_scenario("flat_acquire")), PatternDemonstration)


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (
            ["task.ratio=[2, 4]"],
            "task.ratio must be two coprime integers (a common factor repeats a shorter path), "
            "got [2, 4]",
        ),
        (
            ["task.ratio=[0, 1]"],
            "task.ratio must be two integers in [1, 20] (a:b, the x and y turns of a period), "
            "got [0, 1]",
        ),
        (["task.ratio=[1.5, 2]"], "task.ratio[0] must be an integer, got 1.5"),
        (["task.ratio=[1, 2, 3]"], "task.ratio must have 2 elements, got 3"),
        (["task.pattern=spiral"], None),
        (
            ["task.pattern=lissajous", "dmp.phase_source=afo"],
            "dmp.phase_source must be 'constant' with task.pattern = 'lissajous' and task.ratio "
            "= [5, 3] (the oscillator locks to the tool's x, which turns 5 times a period), got "
            "'afo'",
        ),
        (
            ["task.pattern=ellipse", "surface.kind=bowl", "surface.radius_m=0.3"],
            "surface.radius_m must be in [0.3076, 2] for a bowl with task.stroke_m = 0.12, "
            "task.width_m = 0.05 and tool.pad_radius_m = 0.025 (the normal within 25° of "
            "vertical over the stroke, the radius at least twice the pad's), got 0.3",
        ),
        (
            ["task.pattern=ellipse", "task.width_m=0.2", "surface.work_y_m=0.1"],
            "task.width_m must keep the pattern within the robot's reach, |surface.work_y_m| + "
            "task.width_m <= 0.25 m, got 0.3",
        ),
        (
            ["task.pattern=figure8", "task.stroke_m=0.2", "surface.work_x_m=0.7"],
            "task.stroke_m must keep the pattern within the robot's reach, surface.work_x_m ± "
            "task.stroke_m within [0.25, 0.85] m, got [0.5, 0.9]",
        ),
    ],
)
def test_bad_patterns_get_one_line_naming_the_key(sets: list[str], message: str | None) -> None:
    with pytest.raises(ConfigError) as exc:
        load_scenario("flat_acquire", sets)
    text = str(exc.value)
    assert "\n" not in text
    if message is None:
        assert text.startswith("task.pattern must be one of 'line', 'ellipse'")
    else:
        assert text == message
