"""Tests of wiping.viz.sink: the recorder's options and where a recording goes."""

from __future__ import annotations

import sys

import mujoco
import pytest
from viz_model import XML

from wiping.errors import ConfigError, WipingError
from wiping.viz.recorder import RerunRecorder
from wiping.viz.sink import RerunParams


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(XML)


def test_spawn_without_display_is_a_clear_error(
    model: mujoco.MjModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if not sys.platform.startswith("linux"):
        pytest.skip("display detection is Linux-only")
    with pytest.raises(WipingError, match=r"rerun mode 'spawn' needs a display"):
        RerunRecorder(model, RerunParams(mode="spawn"))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mode": "web"}, "mode must be one of 'save', 'spawn', 'serve', got 'web'"),
        ({"mode": "save"}, "path must be a file name ending in .rrd, got None"),
        ({"mode": "save", "path": "x.mp4"}, "path must be a file name ending in .rrd, got 'x.mp4'"),
        (
            {"mode": "serve"},
            "url must be a running server's rerun+http://HOST:PORT/proxy address, got None",
        ),
        ({"mode": "spawn", "port": 0}, "port must be in [1, 65535], got 0"),
        ({"mode": "spawn", "rate_hz": 0.0}, "rate_hz must be > 0, got 0"),
        ({"mode": "spawn", "force_scale": -1.0}, "force_scale must be > 0, got -1"),
        ({"mode": "spawn", "buffer_frames": 0}, "buffer_frames must be >= 1, got 0"),
    ],
)
def test_bad_options_are_config_errors(kwargs: dict, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        RerunParams(**kwargs)
    assert str(err.value) == message
