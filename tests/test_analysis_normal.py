"""wiping.analysis.normal on synthetic series with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.analysis.normal import angle_deg, normal_metrics
from wiping.analysis.periods import from_period, per_period


def series(n_per: int = 100, periods: int = 3) -> dict[str, np.ndarray]:
    n = n_per * periods
    t = math.radians(20.0)
    normal = np.tile([math.sin(t), 0.0, math.cos(t)], (n, 1))
    s = {
        "period": np.repeat(np.arange(1, periods + 1), n_per),
        "normal_true": normal,
        "force_true": 6.5 * normal,  # 0.5 N above F0
        "force_ref": np.full(n, 6.0),
        "tool_axis": -np.tile([0.0, 0.0, 1.0], (n, 1)),  # pointing straight down: 20° off
        "normal_est": normal.copy(),
        "normal_dmp": normal.copy(),
    }
    s["force_true"][:10] = 0.0  # contact lost for 10 samples of period 1
    return s


def test_per_period_figures() -> None:
    m = normal_metrics(series())
    assert m["normal_force_rms_per_period"][1:] == pytest.approx([0.5, 0.5])
    assert m["normal_force_rms_per_period"][0] == pytest.approx(math.sqrt((90 * 0.25 + 360) / 100))
    assert m["tool_axis_error_deg_per_period"] == pytest.approx([20.0] * 3)
    assert m["normal_estimate_error_deg_per_period"] == pytest.approx([0.0] * 3, abs=1e-6)
    assert m["contact_fraction_per_period"] == pytest.approx([0.9, 1.0, 1.0])
    assert m["tool_axis_error_deg_last_period"] == pytest.approx(20.0)
    assert m["contact_fraction_last_period"] == pytest.approx(1.0)


def test_helpers() -> None:
    a = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert angle_deg(a, np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])) == pytest.approx([0, 90])
    assert per_period(np.array([1, 1, 2]), np.array([3.0, 4.0, 1.0])) == pytest.approx(
        [math.sqrt(12.5), 1.0]
    )
    assert per_period(np.array([1, 1]), np.array([1.0, 0.0]), "mean") == [0.5]
    assert per_period(np.zeros(0, dtype=int), np.zeros(0)) == []
    assert from_period([1.0, 2.0, 3.0], 2) == [2.0, 3.0]
