"""The flat sponge's model (wiping.scene.face): its elements, mount, contact filtering and
sensor; the sphere's scene unchanged."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wiping.errors import ConfigError
from wiping.scene.builder import SceneParams, build_model, static_scene_xml
from wiping.scene.face import (
    DISC_RADIUS_M,
    DISC_RINGS,
    ELEMENT_TRAVEL_M,
    FACE_BODY,
    FACE_GRID,
    FACE_HALF_X_M,
    FACE_HALF_Y_M,
    FACE_JOINTS,
    element_count,
    element_names,
    element_xy,
    face_area_m2,
    face_layout,
    face_plane_normal,
)
from wiping.scene.surface import SurfaceParams, surface_normal
from wiping.scene.tool import ToolParams

FLAT = ToolParams(pad="flat", face_shape="rectangle")


def test_the_elements_cover_the_face_and_the_middle_one_is_the_pad() -> None:
    xy = element_xy()
    assert xy.shape == (FACE_GRID[0] * FACE_GRID[1], 2)
    assert np.allclose(xy[0], 0.0)
    assert xy[:, 0].min() == pytest.approx(-FACE_HALF_X_M)
    assert xy[:, 1].max() == pytest.approx(FACE_HALF_Y_M)
    assert element_names()[0] == "pad"
    assert len(set(element_names())) == len(element_names())
    assert face_area_m2() == pytest.approx(0.12 * 0.05)


def test_the_disc_is_a_centre_and_six_elements_on_its_rim() -> None:
    layout = face_layout("disc")
    assert layout.n == 7 == 1 + sum(count for _, count in DISC_RINGS) == len(element_names("disc"))
    radii = np.hypot(layout.xy[:, 0], layout.xy[:, 1])
    assert radii[0] == 0.0
    rings = sorted(set(np.round(radii, 12)))
    np.testing.assert_allclose(rings, [0.0, DISC_RADIUS_M])
    # one element on the stroke's axis (+x), where a face tilted along the stroke bears
    np.testing.assert_allclose(layout.xy[1], [DISC_RADIUS_M, 0.0], atol=1e-15)
    assert face_area_m2("disc") == pytest.approx(math.pi * DISC_RADIUS_M**2)
    assert layout.edges_m == (DISC_RADIUS_M, DISC_RADIUS_M)
    assert ToolParams().face_shape == "disc"
    with pytest.raises(ConfigError, match="face_shape"):
        ToolParams(face_shape="oval")


def test_the_tilt_stiffness_is_the_mount_in_series_with_the_elements() -> None:
    """Eq. (29)'s k: the disc's rim, 400 N/m · 3 (3 cm)² = 1.08 N m/rad about either axis, in
    series with the mount's 2 N m/rad; the rectangle's 7 × 3 grid is stiffer about y (its
    elements reach 6 cm along x) than about x (2.5 cm); rigid elements leave the mount's."""
    tool = ToolParams()
    k_m, k_e = tool.face_tilt_stiffness_nm_per_rad, tool.face_element_stiffness_n_per_m
    assert (k_m, k_e) == (2.0, 400.0)
    rim = k_e * 3.0 * DISC_RADIUS_M**2
    assert rim == pytest.approx(1.08)
    disc = face_layout("disc").tilt_stiffness(k_m, k_e)
    assert disc == pytest.approx((1.0 / (1.0 / k_m + 1.0 / rim),) * 2)
    assert disc[0] == pytest.approx(0.701, abs=1e-3)
    k_x, k_y = face_layout("rectangle").tilt_stiffness(k_m, k_e)
    assert k_y < k_x < k_m
    assert face_layout("rectangle").tilt_stiffness(k_m, 0.0) == (k_m, k_m)


@pytest.mark.parametrize("stiffness", [0.0, 400.0], ids=["rigid", "sprung"])
@pytest.mark.parametrize("shape", ["rectangle", "disc"])
@pytest.mark.parametrize("kind", ["flat", "tilted", "cylinder", "sinusoidal", "bowl"])
def test_the_flat_pad_builds_on_every_table(kind: str, shape: str, stiffness: float) -> None:
    tool = ToolParams(face_shape=shape, face_element_stiffness_n_per_m=stiffness)
    model = build_model(SceneParams(surface=SurfaceParams(kind=kind), tool=tool))
    n = face_layout(shape).n
    assert element_count(model) == n
    assert model.nq == 7 + 1 + 2 + (n if stiffness else 0)
    assert len(model.key("home").qpos) == model.nq
    face = model.body(FACE_BODY).id
    assert model.body_parentid[face] == model.body("sponge").id
    for name in FACE_JOINTS:
        assert model.joint(name).stiffness[0] == pytest.approx(FLAT.face_tilt_stiffness_nm_per_rad)
    sid = model.sensor("pad_contact").id
    sprung = mujoco.mjtObj.mjOBJ_XBODY  # the subtree: the elements' bodies
    assert model.sensor_objtype[sid] == (sprung if stiffness else mujoco.mjtObj.mjOBJ_BODY)
    assert model.sensor_objid[sid] == face
    # every element touches only the table (contype 1, conaffinity 0: not the arm, not the tool)
    for name in element_names(shape):
        g = model.geom(name)
        assert g.solimp[0] == pytest.approx(tool.contact_solimp[0] / n)
        assert (int(g.contype[0]), int(g.conaffinity[0])) == (1, 0)
        body = int(model.geom_bodyid[g.id])
        assert (int(model.body_parentid[body]) if stiffness else body) == face
    tip = model.site("tool_tip")
    assert model.site_bodyid[tip.id] == face


def test_the_elements_lowest_points_lie_at_the_tool_tip() -> None:
    model = build_model(SceneParams(tool=FLAT))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    tip = data.site("tool_tip").xpos
    axis = data.site("tcp").xmat.reshape(3, 3)[:, 2]
    for name in element_names():
        g = data.geom(name)
        lowest = g.xpos + model.geom(name).size[0] * axis
        assert float((lowest - tip) @ axis) == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(data.site("tcp").xpos, tip, atol=1e-9)


def test_the_sphere_scene_is_what_it_was() -> None:
    # models/scene_sphere.xml is the scene.xml of 0.2 (the sphere was the default then) but for
    # the header's line, and the sphere's scene is still built so
    from wiping.util.resources import checkout_dir

    models = checkout_dir("models")
    assert models is not None
    sphere = SceneParams(tool=ToolParams(pad="sphere"))
    assert static_scene_xml(sphere) == (models / "scene_sphere.xml").read_text()
    assert "the sphere pad" in static_scene_xml(sphere).splitlines()[0]


def test_compliant_elements_each_slide_on_their_own_spring_and_the_sensor_sums_them() -> None:
    from wiping.cell import CellConfig, WipingCell
    from wiping.cell.patch import ContactPatch

    tool = ToolParams(pad="flat", face_shape="rectangle", face_element_stiffness_n_per_m=150.0)
    model = build_model(SceneParams(surface=SurfaceParams(kind="bowl"), tool=tool))
    n = len(element_names())
    assert model.nq == len(model.key("home").qpos) == 7 + 1 + 2 + n
    assert model.sensor_objtype[model.sensor("pad_contact").id] == mujoco.mjtObj.mjOBJ_XBODY
    for i, name in enumerate(element_names()):
        body = model.geom_bodyid[model.geom(name).id]
        assert model.body_parentid[body] == model.body(FACE_BODY).id
        assert model.joint(f"face_element_slide_{i}").stiffness[0] == pytest.approx(150.0)
    # pressed on the table, the sensor's net force is the elements' contacts' (the subtree's)
    cell = WipingCell(CellConfig(scene=SceneParams(tool=tool)))
    patch = ContactPatch(cell.model, cell.data)
    _, rot = cell.ik.site_pose(cell.ik.frame_site_id)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(9))
    for _ in range(round(0.5 / cell.task_dt)):
        cell.set_target(SurfaceParams().work_point - [0.0, 0.0, 0.004], np.zeros(3), quat)
        cell.step_task()
    patch.update()
    assert patch.fraction == 1.0
    fz = float(cell.true_contact_force_world()[2])
    assert fz == pytest.approx(float(patch.forces.sum()), rel=0.02)
    # each element pushed into the face (+), as far as its spring takes its share of the force
    slides = [cell.model.joint(f"face_element_slide_{i}") for i in range(n)]
    q = np.array([cell.data.qpos[int(j.qposadr[0])] for j in slides])
    assert np.all(q > 0.0) and np.all(q < ELEMENT_TRAVEL_M[1])
    assert float(q.sum()) * 150.0 == pytest.approx(fz, rel=0.05)


def test_in_free_air_the_sprung_face_hangs_at_rest() -> None:
    """The sponge's pre-load carries the face's and its elements' weight, each element's spring
    its own: with the tool pointing down nothing moves and the F/T sensor reads only the tool's
    weight (no start-up kick: before, the first tick read ±2.6 N)."""
    from wiping.cell import CellConfig, WipingCell
    from wiping.control.sensor import SensorParams

    cell = WipingCell(CellConfig(sensor=SensorParams(noise_std_n=0.0, filter_order=0)))
    tip = cell.tool_tip_pos()
    for _ in range(20):
        cell.set_target(tip)
        cell.step_task()
        assert np.all(np.abs(cell.sensor.raw_force_site) < 1e-3)
    np.testing.assert_allclose(cell.data.qpos[7:], 0.0, atol=1e-7)


def test_face_plane_normal_is_the_table_normal_where_the_table_is_a_plane() -> None:
    tilted = SurfaceParams(kind="tilted", tilt_deg=20.0)
    wp = np.array(tilted.work_point[:2])
    centres = wp + np.array([[0.0, 0.0], [0.03, -0.02]])
    yaw = np.array([0.0, 0.7])
    n = face_plane_normal(tilted, centres, yaw)
    expected = surface_normal(tilted, centres[:, 0], centres[:, 1]).reshape(-1, 3)
    np.testing.assert_allclose(n, expected, atol=1e-12)


def test_face_plane_normal_on_the_wave_is_the_mean_slope_under_the_face() -> None:
    wave = SurfaceParams(kind="sinusoidal", amplitude_m=0.01, wavelength_m=0.16)
    x0 = wave.work_point[0]
    # on a crest or in a trough the face's plane is level; at the steepest point its slope is
    # the wave's averaged over the face's 12 cm: the fit through the elements' columns u_j gives
    # sum u_j sin(k u_j) / (k sum u_j^2) of the peak slope (0.44 with 7 columns; sinc(0.75 pi)
    # = 0.30 for a continuous face)
    xs = x0 + np.linspace(-0.08, 0.08, 33)
    centres = np.column_stack([xs, np.full(xs.size, wave.work_point[1])])
    n = face_plane_normal(wave, centres, np.zeros(xs.size))
    local = surface_normal(wave, centres[:, 0], centres[:, 1]).reshape(-1, 3)
    tilt, local_tilt = np.arctan2(-n[:, 0], n[:, 2]), np.arctan2(-local[:, 0], local[:, 2])
    steepest = int(np.argmax(np.abs(local_tilt)))
    ratio = math.tan(tilt[steepest]) / math.tan(local_tilt[steepest])
    assert abs(tilt).max() < abs(local_tilt).max()
    u, k = np.unique(element_xy()[:, 0]), 2.0 * math.pi / 0.16
    assert ratio == pytest.approx(np.sum(u * np.sin(k * u)) / (k * np.sum(u * u)), rel=0.02)
