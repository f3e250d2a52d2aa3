"""Tests of wiping.viz.geometry: MuJoCo geoms as Rerun archetypes, height fields, moving bodies."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest
from viz_model import MOVING, XML

from wiping.viz import geometry as geo
from wiping.viz.geometry import GeomEntity, hfield_mesh, model_geometry, moving_bodies


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(XML)


def _values(batch: Any) -> list:
    return list(batch.as_arrow_array().to_pylist())


def _by_path(model: mujoco.MjModel, groups: tuple[int, ...] = (0, 1, 2)) -> dict[str, GeomEntity]:
    return {ge.path: ge for ge in model_geometry(model, groups)}


def test_model_geometry_archetype_per_geom_type(model: mujoco.MjModel) -> None:
    kinds = {p: type(ge.shape).__name__ for p, ge in _by_path(model).items()}
    assert kinds == {
        "world/bodies/world/floor": "Boxes3D",
        "world/bodies/table/surface": "Boxes3D",
        "world/bodies/table/bumps": "Mesh3D",
        "world/bodies/base/base_geom": "Cylinders3D",
        "world/bodies/link1/l1": "Capsules3D",
        "world/bodies/link2/l2": "Capsules3D",
        "world/bodies/body5/geom7": "Ellipsoids3D",
        "world/bodies/body5/geom8": "Ellipsoids3D",
        "world/bodies/body5/geom9": "Mesh3D",
        "world/bodies/marker1/marker1": "Ellipsoids3D",
    }


def test_collision_group_skipped_by_default_and_included_on_request(model: mujoco.MjModel) -> None:
    assert "world/bodies/link1/l1_col" not in _by_path(model)
    assert "world/bodies/link1/l1_col" in _by_path(model, (0, 1, 2, 3))


def test_capsule_is_shifted_to_start_at_minus_half_length(model: mujoco.MjModel) -> None:
    ge = _by_path(model)["world/bodies/link1/l1"]
    shape = ge.shape
    assert _values(shape.lengths) == pytest.approx([0.2])
    assert _values(shape.radii) == pytest.approx([0.04])
    assert _values(shape.translations) == [pytest.approx([0.0, 0.0, -0.1])]
    # geom pose in the body: MuJoCo pos, quaternion converted wxyz -> xyzw
    assert _values(ge.transform.translation) == [pytest.approx([0.0, 0.0, 0.1])]
    assert _values(ge.transform.quaternion) == [pytest.approx([0.0, 0.0, 0.0, 1.0])]


def test_fromto_capsule_pose_is_rotated_to_its_axis(model: mujoco.MjModel) -> None:
    ge = _by_path(model)["world/bodies/link2/l2"]
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "l2")
    w, x, y, z = model.geom_quat[gid]
    assert _values(ge.transform.quaternion) == [pytest.approx([x, y, z, w], abs=1e-6)]
    # the rotated +z axis is the capsule's axis, world ±x
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[gid])
    np.testing.assert_allclose(np.abs(R.reshape(3, 3)[:, 2]), [1.0, 0.0, 0.0], atol=1e-9)


def test_plane_is_a_thin_box_and_infinite_plane_gets_default_extent(model: mujoco.MjModel) -> None:
    shape = _by_path(model)["world/bodies/world/floor"].shape
    half = geo.PLANE_INFINITE_HALF
    assert _values(shape.half_sizes) == [pytest.approx([half, half, geo.PLANE_HALF_THICKNESS])]
    assert _values(shape.centers) == [pytest.approx([0.0, 0.0, -geo.PLANE_HALF_THICKNESS])]


def test_body_pose_times_geom_transform_is_mujocos_geom_pose(model: mujoco.MjModel) -> None:
    """The two-level hierarchy (body pose in world, static geom pose in body) reproduces
    MuJoCo's world geom poses."""
    data = mujoco.MjData(model)
    data.qpos[:] = [0.3, -0.7, 1.1]
    mujoco.mj_kinematics(model, data)
    for ge in model_geometry(model):
        (xyzw,) = _values(ge.transform.quaternion)
        (pos,) = _values(ge.transform.translation)
        q_geom = np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])
        q_world = np.zeros(4)
        mujoco.mju_mulQuat(q_world, data.xquat[ge.body], q_geom)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, q_world)
        p_world = data.xpos[ge.body] + data.xmat[ge.body].reshape(3, 3) @ pos
        np.testing.assert_allclose(p_world, data.geom_xpos[ge.geom], atol=1e-6)
        np.testing.assert_allclose(R, data.geom_xmat[ge.geom], atol=1e-6)


def test_colours_follow_geom_rgba_or_material(model: mujoco.MjModel) -> None:
    geoms = _by_path(model)
    # l1 has material "red" and the default geom rgba -> the material colour
    assert _values(geoms["world/bodies/link1/l1"].shape.colors) == [0xFF0000FF]
    # marker: rgba (0, 1, 0, 0.5)
    assert _values(geoms["world/bodies/marker1/marker1"].shape.colors) == [0x00FF0080]


def test_hfield_mesh_grid_and_winding(model: mujoco.MjModel) -> None:
    verts, tris = hfield_mesh(model, 0)
    assert verts.shape == (12, 3)
    assert tris.shape == (2 * 2 * 3, 3)
    # row 0 is y = -sy, column 0 is x = -sx; z = sz * hfield_data (row-major)
    np.testing.assert_allclose(verts[0, :2], [-0.3, -0.2])
    np.testing.assert_allclose(verts[11, :2], [0.3, 0.2])
    np.testing.assert_allclose(verts[:, 2], 0.05 * model.hfield_data, rtol=1e-6)
    # every triangle winds counter-clockwise seen from +z (normal points up)
    e1 = verts[tris[:, 1]] - verts[tris[:, 0]]
    e2 = verts[tris[:, 2]] - verts[tris[:, 0]]
    assert np.all(np.cross(e1, e2)[:, 2] > 0)


def test_hfield_mesh_matches_mujoco_collision_surface(model: mujoco.MjModel) -> None:
    """Rays cast down onto the height field hit it at the mesh's heights (MuJoCo's own
    geometry), so the row/column convention is the engine's."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "bumps")
    verts, tris = hfield_mesh(model, 0)
    origin = data.geom_xpos[gid]
    hit = np.zeros(1, dtype=np.int32)
    # vertices moved 1 % towards the centre (rays on the rim may miss) and triangle centroids
    probes = np.vstack([verts * [0.99, 0.99, 1.0], verts[tris].mean(axis=1)])
    for v in probes:
        start = origin + [v[0], v[1], 0.06]  # just above the field's top (sz = 0.05)
        dist = mujoco.mj_ray(model, data, start, np.array([0.0, 0.0, -1.0]), None, 1, -1, hit)
        assert hit[0] == gid
        # the mesh is exact at vertices and linear in between, as MuJoCo's prisms
        z_mesh = _mesh_height(verts, tris, v[0], v[1])
        assert 0.06 - dist == pytest.approx(z_mesh, abs=1e-6)


def _mesh_height(verts: np.ndarray, tris: np.ndarray, x: float, y: float) -> float:
    for tri in verts[tris]:
        a, b, c = tri
        m = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
        u, w = np.linalg.solve(m, [x - a[0], y - a[1]])
        if u >= -1e-9 and w >= -1e-9 and u + w <= 1 + 1e-9:
            return float(a[2] + u * (b[2] - a[2]) + w * (c[2] - a[2]))
    raise AssertionError(f"({x}, {y}) outside the mesh")


def test_moving_bodies_are_jointed_or_mocap(model: mujoco.MjModel) -> None:
    names = [model.body(int(b)).name or f"body{int(b)}" for b in moving_bodies(model)]
    assert names == list(MOVING)


def test_wxyz_to_xyzw() -> None:
    np.testing.assert_array_equal(geo.wxyz_to_xyzw(np.array([1.0, 2.0, 3.0, 4.0])), [2, 3, 4, 1])
    np.testing.assert_array_equal(geo.wxyz_to_xyzw(np.eye(4))[0], [0, 0, 0, 1])


def test_entity_name_sanitises() -> None:
    assert geo.entity_name("left arm/link 1", "x") == "left_arm_link_1"
    assert geo.entity_name("", "body7") == "body7"


def test_posed_bodies_are_the_moving_bodies_with_drawn_geometry(model: mujoco.MjModel) -> None:
    geoms = model_geometry(model)
    assert geo.posed_bodies(model, geoms).tolist() == moving_bodies(model).tolist()
    without_marker = [ge for ge in geoms if not ge.path.startswith("world/bodies/marker1/")]
    names = [model.body(int(b)).name for b in geo.posed_bodies(model, without_marker)]
    assert names == ["link1", "link2", ""]
