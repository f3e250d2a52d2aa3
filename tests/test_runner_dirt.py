"""The layer wiped by a run's contact (``wiping.runner.dirt``) and its coverage metrics
(``wiping.analysis.coverage``)."""

from __future__ import annotations

import numpy as np
import pytest

from wiping.analysis.coverage import coverage_metrics
from wiping.runner.dirt import replay, replay_series
from wiping.scene.dirt import CLEAN_LEVEL, CoverageParams, DirtMap, contact_data
from wiping.scene.surface import SurfaceParams

R = 0.025
WORK = np.array([0.55, 0.0])


def line_path(half: float = 0.1, n: int = 400) -> np.ndarray:
    x = np.linspace(WORK[0] - half, WORK[0] + half, n)
    return np.stack([x, np.zeros(n)], axis=1)


def test_replay_gives_per_period_maps_and_the_metrics() -> None:
    n, per = 600, 200
    x = np.linspace(0.45, 0.65, n)
    series = {
        "t": np.arange(n) * 0.004,
        "period": np.repeat([1, 2, 3], per),
        "pad_center": np.stack([x, np.zeros(n), np.full(n, 0.35 + R)], axis=1),
        "force_true": np.tile([0.0, 0.0, 6.0], (n, 1)),
    }
    series["force_true"][400:] = 0.0  # contact lost in period 3: the dirt stays
    contact, fn = contact_data(SurfaceParams(), series["pad_center"], series["force_true"])
    np.testing.assert_allclose(contact[:, 2], 0.35)
    np.testing.assert_allclose(fn, np.where(np.arange(n) < 400, 6.0, 0.0))
    dirt = DirtMap(CoverageParams(), R, line_path(), WORK)
    out = replay(dirt, series["t"], series["period"], contact, fn, np.array([0, 599]))
    a = out.arrays
    frames = a["dirt_frames"]
    assert frames.dtype == np.uint8 and frames.shape[0] == 2
    np.testing.assert_array_equal(frames[1], np.rint(255 * a["dirt_final"]))
    again = replay_series(
        {**series, **a, "contact_point": contact, "normal_force": fn}, np.array([0, 599])
    )
    np.testing.assert_array_equal(again, frames)  # the same layer, wiped again
    assert a["dirt_maps"].shape[0] == 3
    np.testing.assert_array_equal(a["dirt_maps"][2], a["dirt_maps"][1])
    np.testing.assert_array_equal(a["dirt_final"], a["dirt_maps"][2])
    assert out.seconds >= 0.0
    m = coverage_metrics(a, series["t"])
    target = a["dirt_target"]
    assert m["coverage_final"] == pytest.approx(np.mean(a["dirt_final"][target] < CLEAN_LEVEL))
    assert m["dirt_remaining"] == pytest.approx(np.mean(a["dirt_final"][target]))
    assert len(m["coverage_per_period"]) == 3
    if m["time_to_95pct_s"] is not None:
        k = round(m["time_to_95pct_s"] / 0.004)
        assert a["coverage"][k] >= 0.95 > a["coverage"][k - 1]
