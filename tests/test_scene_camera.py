"""The fixed camera's parameters and its pose in the model (wiping.scene.camera)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.scene.camera import CameraParams


def test_rotation_is_a_look_at_with_world_up_in_the_image() -> None:
    p = CameraParams(position_m=(0.0, -1.0, 1.0), look_at_m=(0.0, 0.0, 0.0))
    R = p.rotation()
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(-R[:, 2], np.array([0.0, 1.0, -1.0]) / math.sqrt(2), atol=1e-12)
    np.testing.assert_allclose(R[:, 0], [1.0, 0.0, 0.0], atol=1e-12)  # right: +x
    assert R[2, 1] > 0.0  # up in the image has world +z in it
    q = p.quat()
    assert np.linalg.norm(q) == pytest.approx(1.0)


def test_focal_length_from_the_field_of_view() -> None:
    p = CameraParams(fovy_deg=90.0, height_px=120)
    assert p.focal_px() == pytest.approx(60.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"look_at_m": (0.25, -0.35, 1.05)},
            "look_at_m must be at least 0.1 m from position_m, got 0.05 m",
        ),
        (
            {"position_m": (0.5, 0.0, 1.0), "look_at_m": (0.5, 0.0, 0.3)},
            "look_at_m must not be straight above or below position_m",
        ),
        ({"fovy_deg": 2.0}, "fovy_deg must be in [5, 120], got 2"),
        ({"width_px": 161}, "width_px must be even, got 161"),
        ({"height_px": 8}, "height_px must be in [16, 720], got 8"),
        ({"rate_hz": 0.0}, "rate_hz must be in (0, 250], got 0"),
        ({"latency_s": -0.01}, "latency_s must be in [0, 1], got -0.01"),
        ({"position_m": (0.0, 1.0)}, "position_m must have 3 elements, got 2"),
    ],
)
def test_bad_camera_parameters_are_one_line_errors(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as info:
        CameraParams(**kwargs)  # type: ignore[arg-type]
    assert str(info.value) == message


def test_camera_coordinates_are_bounded() -> None:
    with pytest.raises(ConfigError) as info:
        CameraParams(position_m=(1e300, 0.0, 1.0))
    assert str(info.value) == "position_m must be in [-10, 10], got 1e+300"
