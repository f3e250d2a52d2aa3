"""Marker detection and tracking (wiping.perception.tracker): the geometry on synthetic data, the
temporal logic on scripted frames. Real rendered frames: test_perception_pipeline.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.perception.tracker import (
    Intrinsics,
    MarkerTracker,
    TrackerParams,
    back_project,
    colour_mask,
    detect,
    fit_sphere_centre,
    planes,
)

K = Intrinsics.from_fovy(160, 120, 25.0)
CAM_T = np.array([0.25, -0.35, 1.10])


def _rotation() -> np.ndarray:
    fwd = np.array([0.66, 0.0, 0.36]) - CAM_T
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return np.column_stack([right, np.cross(right, fwd), -fwd])


CAM_R = _rotation()


def test_back_projection_inverts_the_projection() -> None:
    rng = np.random.default_rng(1)
    pts = np.array([0.66, 0.0, 0.36]) + rng.uniform(-0.1, 0.1, size=(50, 3))
    uv = K.project(pts, CAM_T, CAM_R)
    z = -((pts - CAM_T) @ CAM_R)[:, 2]
    back = back_project(uv[:, 0] - 0.5, uv[:, 1] - 0.5, z, K, CAM_T, CAM_R)
    np.testing.assert_allclose(back, pts, atol=1e-12)


def test_intrinsics_from_the_field_of_view() -> None:
    k = Intrinsics.from_fovy(160, 120, 90.0)
    assert (k.f, k.cu, k.cv) == (pytest.approx(60.0), 80.0, 60.0)


@pytest.mark.parametrize("cap_deg", [80.0, 40.0])
def test_sphere_centre_from_a_visible_cap(cap_deg: float) -> None:
    """Points on the camera-facing cap (80° half angle, or 40°: most of it hidden) give the
    centre, where their mean is off by about half a radius."""
    rho, centre = 0.02, np.array([0.7, 0.02, 0.36])
    view = (centre - CAM_T) / np.linalg.norm(centre - CAM_T)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(400, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cap = d[(d @ -view) > math.cos(math.radians(cap_deg))]
    pts = centre + rho * cap
    assert np.linalg.norm(pts.mean(axis=0) - centre) > 0.3 * rho
    np.testing.assert_allclose(fit_sphere_centre(pts, rho, CAM_T), centre, atol=2e-6)


def test_colour_mask_takes_dominant_colours_only() -> None:
    rgb = np.array(
        [
            [
                [230, 30, 30],
                [120, 15, 15],
                [245, 115, 5],
                [220, 170, 130],
            ],  # red, dark red, orange, skin
            [
                [30, 76, 230],
                [40, 60, 90],
                [210, 205, 195],
                [20, 20, 20],
            ],  # blue, floor, table, dark
        ],
        dtype=np.uint8,
    )
    p = TrackerParams()
    red = colour_mask(rgb, 0, p)
    blue = colour_mask(planes(rgb), 2, p)
    assert red.tolist() == [[True, True, False, False], [False, False, False, False]]
    assert blue.tolist() == [[False, False, False, False], [True, False, False, False]]


def test_detect_on_a_synthetic_frame_ignores_far_pixels_and_stray_pixels() -> None:
    """A red disc at the projection of a sphere (with its true depths), a red patch on the floor
    (too far) and a few red pixels elsewhere: the centre is the sphere's."""
    rho, centre = 0.02, np.array([0.70, 0.0, 0.37])
    H, W = K.height, K.width
    v, u = np.mgrid[0:H, 0:W]
    rays = np.stack([(u + 0.5 - K.cu) / K.f, -(v + 0.5 - K.cv) / K.f, -np.ones_like(u, float)], -1)
    dirs = rays @ CAM_R.T  # world direction per pixel, scaled so that the axial depth is 1
    oc = CAM_T - centre
    a = np.einsum("hwi,hwi->hw", dirs, dirs)
    b = 2.0 * np.einsum("hwi,i->hw", dirs, oc)
    c = oc @ oc - rho * rho
    disc = b * b - 4 * a * c
    hit = disc > 0
    depth = np.full((H, W), 3.0, dtype=np.float32)
    depth[hit] = ((-b - np.sqrt(np.where(hit, disc, 0.0))) / (2 * a))[hit]
    rgb = np.full((H, W, 3), 200, dtype=np.uint8)
    rgb[hit] = (220, 30, 30)
    rgb[:10, :20] = (220, 30, 30)  # far away: the floor
    rgb[100:102, 150:152] = (220, 30, 30)  # 4 stray pixels, near but far from the marker
    depth[100:102, 150:152] = 0.9
    det = detect(rgb, depth, 0, K, CAM_T, CAM_R, rho, TrackerParams())
    assert det.found and det.pixels == int(hit.sum())
    np.testing.assert_allclose(det.position, centre, atol=5e-4)
    assert det.box[0] <= det.pixel[0] <= det.box[2] and det.box[1] <= det.pixel[1] <= det.box[3]
    small = detect(rgb, depth, 2, K, CAM_T, CAM_R, rho, TrackerParams())
    assert not small.found and small.pixels == 0


def test_tracker_delivers_after_the_latency_holds_then_drops() -> None:
    tr = MarkerTracker(2, latency_s=0.033, hold_s=0.1)
    a, b = np.array([0.7, 0.0, 0.35]), np.array([0.7, 0.0, 0.39])
    nan = np.full(3, math.nan)
    tr.add_frame(0.0, np.stack([a, b]))
    assert np.isnan(tr.update(0.032)).all()  # not yet available
    np.testing.assert_array_equal(tr.update(0.033), [a, b])
    for k in range(1, 6):  # marker 2 unseen from the second frame on
        tr.add_frame(k / 30, np.stack([a + 0.001 * k, nan]))
    out = tr.update(3 / 30 + 0.033)  # frame 3: 0.1 s after marker 2 was last seen: held
    np.testing.assert_array_equal(out, [a + 0.003, b])
    out = tr.update(4 / 30 + 0.033)  # frame 4: 0.133 s: dropped
    np.testing.assert_array_equal(out[0], a + 0.004)
    assert np.isnan(out[1]).all()
    tr.add_frame(6 / 30, np.stack([nan, b]))
    out = tr.update(1.0)
    np.testing.assert_array_equal(out, [a + 0.005, b])  # seen again; marker 1 held


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dominance": 1.0}, "dominance must be in [1.2, 10], got 1"),
        ({"min_level": 300}, "min_level must be in [0, 255], got 300"),
        ({"min_pixels": 2}, "min_pixels must be in [3, 10000], got 2"),
        ({"max_depth_m": 0.0}, "max_depth_m must be in (0, 100], got 0"),
        ({"hold_s": 11.0}, "hold_s must be in [0, 10], got 11"),
    ],
)
def test_bad_tracker_parameters_are_one_line_errors(
    kwargs: dict[str, object], message: str
) -> None:
    with pytest.raises(ConfigError) as info:
        TrackerParams(**kwargs)  # type: ignore[arg-type]
    assert str(info.value) == message


def test_search_window_grows_the_last_box_and_is_clipped() -> None:
    from wiping.perception.tracker import search_window

    assert search_window(np.full(4, math.nan), 160, 120) is None
    assert search_window(np.array([10.0, 20.0, 20.0, 26.0]), 160, 120) == (0, 14, 30, 32)
    assert search_window(np.array([150.0, 110.0, 158.0, 118.0]), 160, 120) == (142, 102, 160, 120)


def test_detect_in_a_window_reports_full_image_coordinates() -> None:
    rgb = np.full((120, 160, 3), 200, dtype=np.uint8)
    rgb[50:56, 70:76] = (220, 30, 30)
    depth = np.full((120, 160), 0.9, dtype=np.float32)
    p = TrackerParams()
    whole = detect(rgb, depth, 0, K, CAM_T, CAM_R, 0.02, p)
    inside = detect(rgb, depth, 0, K, CAM_T, CAM_R, 0.02, p, window=(60, 40, 90, 70))
    outside = detect(rgb, depth, 0, K, CAM_T, CAM_R, 0.02, p, window=(0, 0, 40, 40))
    assert whole.found and inside.found and not outside.found
    np.testing.assert_array_equal(inside.box, [70.0, 50.0, 76.0, 56.0])
    np.testing.assert_allclose(inside.position, whole.position, atol=1e-12)
