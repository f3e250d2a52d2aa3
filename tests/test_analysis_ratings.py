"""What the tempo governor did to a run (wiping.analysis.ratings): the periods as executed, the
stroke as wiped, and the summary's one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import load_scenario
from wiping.analysis.ratings import (
    demonstrated_stroke,
    governor_note,
    principal_axis,
    ratings_metrics,
)

from helpers import governed_series


def test_periods_as_executed_and_the_stroke_as_wiped() -> None:
    m = ratings_metrics(load_scenario("flat_acquire"), governed_series([1.0, 0.5, 0.8]))
    assert m["effective_period_s_per_period"] == pytest.approx([2.0, 4.0, 2.5])
    assert m["nominal_period_s_per_period"] == pytest.approx([2.0, 2.0, 2.0])
    assert m["governor_slowdown"] == pytest.approx(8.5 / 6.0 - 1.0)
    assert m["phase_rate_scale_min"] == 0.5
    assert m["stroke_extent_m_per_period"] == pytest.approx([0.2, 0.2, 0.2], rel=1e-4)
    assert m["commanded_extent_m_per_period"] == m["stroke_extent_m_per_period"]
    assert m["stroke_extent_m_demonstrated"] == pytest.approx(0.24, rel=0.01)  # ± stroke_m


def test_the_summary_says_when_and_how_much_the_governor_slowed_a_run() -> None:
    sc = load_scenario("flat_acquire")
    assert governor_note(ratings_metrics(sc, governed_series([1.0, 1.0]))) is None
    note = governor_note(ratings_metrics(sc, governed_series([1.0, 0.5, 0.8])))
    assert note == (
        "the tempo governor kept the joints within their ratings: mean period 2.83 s against "
        "2.00 s asked (+42 %), phase rate down to 0.50 of Ω"
    )


def test_the_stroke_direction_is_the_demonstrations_principal_axis() -> None:
    axis, extent = demonstrated_stroke(load_scenario("area_lissajous"))
    np.testing.assert_allclose(axis, [1.0, 0.0], atol=1e-9)  # 0.24 m along x, 0.16 m along y
    assert extent == pytest.approx(0.24, rel=1e-3)
    diagonal = np.array([[t, t] for t in np.linspace(-1.0, 1.0, 11)])
    np.testing.assert_allclose(principal_axis(diagonal), [math.sqrt(0.5)] * 2)
    np.testing.assert_allclose(principal_axis(-diagonal), [math.sqrt(0.5)] * 2)
