"""Inertia plausibility: the bound, the triangle inequality, the uniform-solid mesh inertia."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest

from wiping.errors import ModelError
from wiping.scene.inertia import (
    check_body,
    mesh_centroid,
    mesh_geom_triangles,
    principal,
    solid_mesh_inertia,
)

# Unit cube [0, 1]^3 as 12 outward-oriented triangles.
_CUBE_V = np.array(list(itertools.product((0.0, 1.0), repeat=3)))
_CUBE_F = np.array(
    [
        [0, 3, 2], [0, 1, 3],  # x = 0
        [4, 7, 5], [4, 6, 7],  # x = 1
        [0, 5, 1], [0, 4, 5],  # y = 0
        [2, 7, 6], [2, 3, 7],  # y = 1
        [0, 6, 4], [0, 2, 6],  # z = 0
        [1, 7, 3], [1, 5, 7],  # z = 1
    ]
)  # fmt: skip


def _box_body_model(
    half: tuple[float, float, float], mass: float, moments: list[float]
) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="b", mass=mass, inertia=moments, explicitinertial=True)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), density=0.0)
    body.add_joint(type=mujoco.mjtJoint.mjJNT_FREE)
    return spec.compile()


def _box_moments(mass: float, dims: tuple[float, float, float]) -> list[float]:
    a, b, c = dims
    return [mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12]


def test_unit_cube_solid_inertia_centroid_and_corner() -> None:
    tri = _CUBE_V[_CUBE_F]
    assert np.allclose(mesh_centroid(tri), [0.5, 0.5, 0.5])
    assert np.allclose(solid_mesh_inertia(tri, 6.0), np.eye(3))  # m/6 per axis, m = 6 kg
    # About the corner: parallel-axis theorem, I = I_c + m (|d|^2 1 - d d^T), d = (0.5, 0.5, 0.5).
    d = np.full(3, 0.5)
    expected = np.eye(3) + 6.0 * (d @ d * np.eye(3) - np.outer(d, d))
    assert np.allclose(solid_mesh_inertia(tri, 6.0, about=np.zeros(3)), expected)


def test_inside_out_mesh_is_rejected() -> None:
    tri = _CUBE_V[_CUBE_F][:, ::-1]
    with pytest.raises(ModelError, match=r"^mesh encloses no positive volume \(signed volume -1"):
        solid_mesh_inertia(tri, 1.0)


def test_mesh_inertia_matches_mujoco() -> None:
    """A compiled mesh geom (MuJoCo recentres it): our solid inertia equals MuJoCo's."""
    spec = mujoco.MjSpec()
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    verts = (_CUBE_V * [0.3, 0.1, 0.2] + [0.05, -0.02, 0.1]).ravel().tolist()
    spec.add_mesh(name="m", uservert=verts, userface=_CUBE_F.ravel().tolist())
    body = spec.worldbody.add_body(name="b", pos=[0.1, 0.2, 0.3])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="m", mass=2.0)
    model = spec.compile()
    tri = mesh_geom_triangles(model, 0)
    moments, _ = principal(solid_mesh_inertia(tri, 2.0))
    assert np.allclose(np.sort(moments), np.sort(model.body_inertia[1]), rtol=1e-6)
    assert np.allclose(mesh_centroid(tri), model.body_ipos[1], atol=1e-9)


def test_principal_round_trip() -> None:
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    tensor = q @ np.diag([0.01, 0.02, 0.025]) @ q.T
    moments, quat = principal(tensor)
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, quat)
    r = r.reshape(3, 3)
    assert np.allclose(moments, [0.01, 0.02, 0.025])
    assert np.allclose(r @ np.diag(moments) @ r.T, tensor)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_solid_box_passes_with_a_third_of_the_bound() -> None:
    """Solid box a x b x c: I_x = m (b² + c²)/12, bound m max(y² + z²) = m (b² + c²)/4."""
    dims = (0.1, 0.2, 0.3)
    model = _box_body_model((0.05, 0.1, 0.15), 2.0, _box_moments(2.0, dims))
    check = check_body(model, 1)
    assert check.plausible
    assert check.worst_ratio == pytest.approx(1.0 / 3.0)


def test_too_large_inertia_fails_the_bound() -> None:
    moments = [4.0 * v for v in _box_moments(2.0, (0.1, 0.2, 0.3))]
    check = check_body(_box_body_model((0.05, 0.1, 0.15), 2.0, moments), 1)
    assert check.triangle_ok
    assert not check.within_bounds and not check.plausible
    assert check.worst_ratio == pytest.approx(4.0 / 3.0)


def test_triangle_inequality() -> None:
    model = _box_body_model((0.5, 0.5, 0.5), 1.0, [0.01, 0.01, 0.01])
    model.body_inertia[1] = [0.01, 0.01, 0.05]  # MuJoCo's compiler would refuse this
    check = check_body(model, 1)
    assert check.within_bounds
    assert not check.triangle_ok and not check.plausible


def test_body_without_geometry() -> None:
    spec = mujoco.MjSpec()
    spec.worldbody.add_body(name="bare", mass=1.0, inertia=[1e-3] * 3, explicitinertial=True)
    with pytest.raises(ModelError, match=r"^body 'bare' has no geometry to check against$"):
        check_body(spec.compile(), 1)
