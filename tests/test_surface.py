"""Surface parameters and the analytic height/normal, checked against ray casts on the model."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wiping.errors import ConfigError
from wiping.scene.builder import SURFACE_GEOM, SceneParams, build_model
from wiping.scene.surface import (
    BOWL_RIM_DEG,
    SurfaceParams,
    closest_point,
    hfield_spacing,
    max_curvature,
    surface_height,
    surface_normal,
)

RAY_GROUPS = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # group 0 only: surface (and floor)


def _stroke_points(n: int = 250) -> tuple[np.ndarray, np.ndarray]:
    """Seeded points covering the stroke x in [0.40, 0.70] (plus margin) and |y| <= 0.1."""
    rng = np.random.default_rng(3)
    return rng.uniform(0.38, 0.72, n), rng.uniform(-0.1, 0.1, n)


def _ray_heights(surface: SurfaceParams, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    model = build_model(SceneParams(surface=surface))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geomid = np.zeros(1, dtype=np.int32)
    out = np.empty(xs.shape)
    down = np.array([0.0, 0.0, -1.0])
    for i, (x, y) in enumerate(zip(xs, ys, strict=True)):
        dist = mujoco.mj_ray(model, data, np.array([x, y, 1.0]), down, RAY_GROUPS, 1, -1, geomid)
        assert geomid[0] == model.geom(SURFACE_GEOM).id
        out[i] = 1.0 - dist
    return out


def _surface_id(s: SurfaceParams) -> str:
    if s.kind in ("cylinder", "bowl"):
        return f"{s.kind}-{s.radius_m:g}"
    return f"{s.kind}-{s.tilt_deg:g}-{s.direction_deg:g}"


SIMULATED = [
    SurfaceParams(kind="flat"),
    SurfaceParams(kind="tilted", tilt_deg=5.0),
    SurfaceParams(kind="tilted", tilt_deg=10.0),
    SurfaceParams(kind="sinusoidal", amplitude_m=0.005, wavelength_m=0.16),
    SurfaceParams(kind="sinusoidal", amplitude_m=0.005, wavelength_m=0.16, direction_deg=30.0),
    SurfaceParams(kind="tilted", tilt_deg=25.0),
    SurfaceParams(kind="sinusoidal", amplitude_m=0.010, wavelength_m=0.16),
    SurfaceParams(kind="cylinder", radius_m=0.3),
    SurfaceParams(kind="bowl", radius_m=0.5),
]


@pytest.mark.parametrize("surface", SIMULATED, ids=_surface_id)
def test_height_matches_ray_casts(surface: SurfaceParams) -> None:
    xs, ys = _stroke_points()
    err = _ray_heights(surface, xs, ys) - surface_height(surface, xs, ys)
    assert np.max(np.abs(err)) < 5e-4


@pytest.mark.parametrize("surface", SIMULATED[1:], ids=_surface_id)
def test_normal_matches_ray_casts(surface: SurfaceParams) -> None:
    """Central differences (±1 cm) of the ray-cast heights give the normal within 1 deg."""
    xs, ys = _stroke_points(60)
    h = 0.01
    dzdx = (_ray_heights(surface, xs + h, ys) - _ray_heights(surface, xs - h, ys)) / (2 * h)
    dzdy = (_ray_heights(surface, xs, ys + h) - _ray_heights(surface, xs, ys - h)) / (2 * h)
    n_ray = np.stack([-dzdx, -dzdy, np.ones_like(xs)], axis=-1)
    n_ray /= np.linalg.norm(n_ray, axis=-1, keepdims=True)
    cos = np.sum(n_ray * surface_normal(surface, xs, ys), axis=-1)
    assert np.degrees(np.arccos(np.clip(cos.min(), -1.0, 1.0))) < 1.0


def test_tilted_box_orientation_is_the_normal() -> None:
    surface = SurfaceParams(kind="tilted", tilt_deg=10.0)
    model = build_model(SceneParams(surface=surface))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    z_axis = data.geom(SURFACE_GEOM).xmat.reshape(3, 3)[:, 2]
    assert np.allclose(z_axis, surface_normal(surface, 0.55, 0.0), atol=1e-9)


def test_formulas() -> None:
    flat = SurfaceParams()
    assert surface_height(flat, 0.4, 0.2) == pytest.approx(0.35)
    assert np.allclose(surface_normal(flat, 0.4, 0.2), [0.0, 0.0, 1.0])
    tilt = SurfaceParams(kind="tilted", tilt_deg=5.0)
    assert surface_height(tilt, 0.55, 0.1) == pytest.approx(0.35)
    assert surface_height(tilt, 0.65, 0.0) == pytest.approx(0.35 - 0.1 * math.tan(math.radians(5)))
    t = math.radians(5.0)
    assert np.allclose(surface_normal(tilt, 0.7, 0.0), [math.sin(t), 0.0, math.cos(t)])
    sine = SurfaceParams(kind="sinusoidal", amplitude_m=0.005, wavelength_m=0.16)
    assert surface_height(sine, 0.55 + 0.04, 0.3) == pytest.approx(0.355)
    assert surface_height(sine, 0.55 - 0.04, 0.0) == pytest.approx(0.345)
    g = 2 * math.pi * 0.005 / 0.16
    assert np.allclose(surface_normal(sine, 0.55, 0.0), np.array([-g, 0.0, 1.0]) / math.hypot(g, 1))


@pytest.mark.parametrize("surface", SIMULATED, ids=_surface_id)
def test_normal_is_unit_and_matches_gradient(surface: SurfaceParams) -> None:
    xs, ys = _stroke_points(40)
    n = surface_normal(surface, xs, ys)
    assert n.shape == (40, 3)
    assert np.allclose(np.linalg.norm(n, axis=-1), 1.0)
    h = 1e-6
    gx = (surface_height(surface, xs + h, ys) - surface_height(surface, xs - h, ys)) / (2 * h)
    gy = (surface_height(surface, xs, ys + h) - surface_height(surface, xs, ys - h)) / (2 * h)
    assert np.allclose(n[:, 0] / n[:, 2], -gx, atol=1e-6)
    assert np.allclose(n[:, 1] / n[:, 2], -gy, atol=1e-6)


def test_vectorized_broadcasting() -> None:
    sine = SurfaceParams(kind="sinusoidal")
    z = surface_height(sine, np.linspace(0.4, 0.7, 5)[None, :], np.linspace(-0.1, 0.1, 3)[:, None])
    assert z.shape == (3, 5)
    assert surface_normal(sine, np.zeros((3, 5)), 0.0).shape == (3, 5, 3)
    assert surface_height(SurfaceParams(), 0.5, 0.0).shape == ()


def test_hfield_spacing() -> None:
    assert hfield_spacing(SurfaceParams(kind="sinusoidal")) == pytest.approx(0.005)
    fine = SurfaceParams(kind="sinusoidal", amplitude_m=0.0035, wavelength_m=0.05)
    delta = hfield_spacing(fine)
    kappa = 0.0035 * (2 * math.pi / 0.05) ** 2
    assert delta < 0.005
    assert kappa * 2 * delta**2 / 8 <= 5e-5 + 1e-12


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tilt_deg": 26.0, "kind": "tilted"}, "tilt_deg must be in [0, 25], got 26"),
        ({"tilt_deg": -1.0}, "tilt_deg must be in [0, 25], got -1"),
        ({"wavelength_m": 0.0}, "wavelength_m must be in [0.01, 100], got 0"),
        ({"wavelength_m": -0.1}, "wavelength_m must be in [0.01, 100], got -0.1"),
        ({"wavelength_m": 5e-324}, "wavelength_m must be in [0.01, 100], got 4.94066e-324"),
        (
            {"kind": "wavy"},
            "kind must be one of 'flat', 'tilted', 'sinusoidal', 'cylinder', 'bowl', got 'wavy'",
        ),
        ({"kind": "sinusoidal", "amplitude_m": 0.0}, "amplitude_m must be > 0, got 0"),
        ({"amplitude_m": 0.05}, "amplitude_m must be in [0, 0.015], got 0.05"),
        (
            {"kind": "sinusoidal", "amplitude_m": 0.012, "wavelength_m": 0.16},
            "amplitude_m must be in (0, 0.0118744] for wavelength_m = 0.16 (the steepest slope "
            "2π amplitude_m / wavelength_m within tan 25°), got 0.012",
        ),
        ({"radius_m": 0.0}, "radius_m must be in (0, 2], got 0"),
        ({"height_m": 1.0}, "height_m must be in [0.25, 0.45], got 1"),
        ({"direction_deg": math.nan}, "direction_deg must be finite, got nan"),
    ],
)
def test_bad_input(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        SurfaceParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


@pytest.mark.parametrize("surface", SIMULATED, ids=_surface_id)
def test_closest_point_is_the_foot_of_the_normal(surface: SurfaceParams) -> None:
    """For points 2.5 cm (a pad radius) above the top: the foot point lies on the surface, the
    surface normal there points back at the point, and it is at the distance along it."""
    xs, ys = _stroke_points(60)
    foot0 = np.stack([xs, ys, surface_height(surface, xs, ys)], axis=-1)
    p = foot0 + 0.025 * surface_normal(surface, xs, ys)
    foot = closest_point(surface, p)
    np.testing.assert_allclose(
        foot[:, 2], surface_height(surface, foot[:, 0], foot[:, 1]), atol=1e-9
    )
    np.testing.assert_allclose(foot, foot0, atol=1e-7)
    n = surface_normal(surface, foot[:, 0], foot[:, 1])
    np.testing.assert_allclose(p - foot, 0.025 * n, atol=1e-7)


def test_curved_formulas_and_the_bowl_rim() -> None:
    cyl = SurfaceParams(kind="cylinder", radius_m=0.3)
    assert surface_height(cyl, 0.55, 0.2) == pytest.approx(0.35)
    assert surface_height(cyl, 0.67, 0.0) == pytest.approx(0.35 - 0.3 + math.sqrt(0.09 - 0.0144))
    np.testing.assert_allclose(surface_normal(cyl, 0.67, 0.0)[[0, 1]], [0.4, 0.0])
    bowl = SurfaceParams(kind="bowl", radius_m=0.5)
    assert surface_height(bowl, 0.55, 0.0) == pytest.approx(0.35)
    np.testing.assert_allclose(surface_normal(bowl, 0.67, 0.0)[0], -0.12 / 0.5)
    rim = 0.5 * math.sin(math.radians(BOWL_RIM_DEG))
    z_rim = 0.35 + 0.5 * (1 - math.cos(math.radians(BOWL_RIM_DEG)))
    assert surface_height(bowl, 0.55 + rim + 0.01, 0.0) == pytest.approx(z_rim)
    np.testing.assert_allclose(surface_normal(bowl, 0.55 + rim + 0.01, 0.0), [0.0, 0.0, 1.0])
    assert max_curvature(bowl) == pytest.approx(2.0)
    assert max_curvature(SurfaceParams(kind="tilted", tilt_deg=5.0)) == 0.0
    assert hfield_spacing(bowl) == pytest.approx(0.005)
