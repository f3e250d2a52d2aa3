"""Tests of wiping.viz.frames: the display-rate throttle, and the frames it picks from a finished
run's times (the buffered frames are read back from a recording in test_viz_rerun.py)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from viz_model import XML

from wiping.viz.frames import frame_indices
from wiping.viz.recorder import RerunRecorder
from wiping.viz.sink import RerunParams


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(XML)


def _save(path: Path, **kwargs: object) -> RerunParams:
    return RerunParams(mode="save", path=path, **kwargs)


def test_frame_due_is_the_display_rate_throttle(model: mujoco.MjModel, tmp_path: Path) -> None:
    rec = RerunRecorder(model, _save(tmp_path / "f.rrd", rate_hz=10.0))
    taken = [k for k in range(25) if rec.frame_due(k * 0.01)]
    assert taken == [0, 10, 20]
    # a step larger than the display period takes a frame every call
    assert rec.frame_due(0.35)
    assert rec.frame_due(0.5)
    assert not rec.frame_due(0.55)
    rec.close()
    rec.close()  # idempotent


def test_frame_indices_follow_the_throttle(model: mujoco.MjModel, tmp_path: Path) -> None:
    rec = RerunRecorder(model, _save(tmp_path / "f.rrd"))
    t = np.arange(500) * 0.004
    due = [i for i, ti in enumerate(t) if rec.frame_due(float(ti))]
    np.testing.assert_array_equal(frame_indices(t, 30.0), due)
    rec.close()
