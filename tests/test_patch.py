"""The flat pad's contact (wiping.cell.patch): the patch and centre of pressure from MuJoCo's
contacts, and the centre of pressure from the F/T sensor's wrench (eq. (28))."""

from __future__ import annotations

import math
from functools import cache

import mujoco
import numpy as np
import pytest

from wiping.adaptation.normal import tilt_quat
from wiping.cell import CellConfig, WipingCell
from wiping.cell.patch import (
    MIN_FORCE_N,
    ContactPatch,
    cop_from_wrench,
    mask_elements,
    tilt_from_cop,
)
from wiping.runner.surface_frame import quat_mul
from wiping.scene.builder import SceneParams
from wiping.scene.face import DISC_RADIUS_M, FACE_HALF_X_M, FACE_HALF_Y_M, face_layout
from wiping.scene.surface import SurfaceParams
from wiping.scene.tool import ToolParams


def test_cop_from_a_wrench_about_the_sensor() -> None:
    # a normal force F_n at face point (px, py), the face L below the sensor (site z down the
    # axis; face y is site -y): the wrench on the tool about the site origin
    fn, px, py, lever = 6.0, 0.03, -0.01, 0.128
    point = np.array([px, -py, lever])  # site frame
    force = np.array([0.8, -0.5, -fn])  # with friction in the face plane
    torque = np.cross(point, force)
    cx, cy, got_fn = cop_from_wrench(force, torque, lever)
    assert (cx, cy, got_fn) == pytest.approx((px, py, fn), abs=1e-12)
    assert cop_from_wrench(force * 0.01, torque * 0.01, lever) == (0.0, 0.0, pytest.approx(0.06))
    assert MIN_FORCE_N > 0.06


def test_tilt_from_cop_is_bounded_by_each_edge() -> None:
    assert tilt_from_cop(0.01, -0.02, 6.0, (2.0, 3.0)) == pytest.approx((0.03, -0.04))
    edge_x, edge_y = FACE_HALF_X_M * 6.0 / 2.0, FACE_HALF_Y_M * 6.0 / 3.0
    assert tilt_from_cop(1.0, -1.0, 6.0, (2.0, 3.0)) == pytest.approx((edge_x, -edge_y))
    assert tilt_from_cop(0.0, 0.1, 6.0, (2.0, 2.0), (0.03, 0.03)) == pytest.approx((0.0, 0.09))


def test_mask_elements() -> None:
    assert mask_elements(0b101, 4).tolist() == [True, False, True, False]


RIGID = 0.0
"""``tool.face_element_stiffness_n_per_m`` of a face whose elements are rigid on it."""
SPRUNG = ToolParams().face_element_stiffness_n_per_m
"""The default: each element on its own spring."""


@cache
def press(
    tilt_deg: float, tool_deg: float, shape: str = "rectangle", stiffness: float = RIGID
) -> tuple[WipingCell, ContactPatch]:
    """Press the flat pad (its elements ``stiffness``, N/m) on a table tilted by ``tilt_deg``
    with the tool turned by ``tool_deg`` about y (both ramped over 1 s), hold 1 s: the cell and
    its patch, read."""
    kind = "tilted" if tilt_deg else "flat"
    surface = SurfaceParams(kind=kind, tilt_deg=tilt_deg if tilt_deg else 5.0)
    tool = ToolParams(face_shape=shape, face_element_stiffness_n_per_m=stiffness)
    cell = WipingCell(CellConfig(scene=SceneParams(surface=surface, tool=tool)))
    patch = ContactPatch(cell.model, cell.data)
    th = math.radians(tilt_deg)
    n = np.array([math.sin(th), 0.0, math.cos(th)])
    _, rot = cell.ik.site_pose(cell.ik.frame_site_id)
    home = np.zeros(4)
    mujoco.mju_mat2Quat(home, rot.reshape(9))
    wp = surface.work_point
    ticks = round(1.0 / cell.task_dt)
    for k in range(2 * ticks):
        s = min(k / ticks, 1.0)
        quat = quat_mul(tilt_quat(0.0, math.radians(tool_deg) * s), home)
        cell.set_target(wp - n * 0.004 * s, np.zeros(3), quat)
        cell.step_task()
    patch.update()
    return cell, patch


def pressed(
    tilt_deg: float, tool_deg: float, shape: str = "rectangle", stiffness: float = RIGID
) -> tuple[float, np.ndarray, np.ndarray, float]:
    """:func:`press`: (area fraction, CoP from the contacts, from the sensor, F_n)."""
    cell, patch = press(tilt_deg, tool_deg, shape, stiffness)
    sensor = cell.sensor
    lever = 0.13 - float(cell.data.qpos[7])
    cx, cy, fn = cop_from_wrench(sensor.force_site, sensor.torque_site, lever)
    return patch.fraction, patch.cop.copy(), np.array([cx, cy]), fn


def test_an_aligned_face_bears_on_its_whole_area() -> None:
    area, cop, cop_sensor, fn = pressed(0.0, 0.0)
    assert area == 1.0
    assert fn > 3.0
    assert np.hypot(*cop) < 0.002
    assert np.hypot(*(cop_sensor - cop)) < 0.004


def test_a_tilted_face_bears_on_its_edge() -> None:
    # the tool pointing down on the 10° table: 10° against the face, 5° of it on the mount
    area, cop, cop_sensor, _fn = pressed(10.0, 0.0)
    assert area < 0.5
    assert cop[0] > 0.8 * FACE_HALF_X_M  # on the +x edge, the one the slope raises
    assert abs(cop[1]) < 0.005
    assert np.hypot(*(cop_sensor - cop)) < 0.006  # the face turned 5° on its mount


def test_a_slightly_turned_face_still_bears_fully_and_the_sensor_sees_where() -> None:
    area, cop, cop_sensor, _fn = pressed(0.0, 2.0)
    assert area == 1.0
    assert abs(cop[0]) > 0.003  # the mount's spring shifts the pressure toward one end
    assert np.hypot(*(cop_sensor - cop)) < 0.004


def test_a_disc_bears_on_its_whole_area_aligned_and_on_its_rim_tilted() -> None:
    area, cop, cop_sensor, fn = pressed(0.0, 0.0, "disc")
    assert area == 1.0 and fn > 3.0
    assert np.hypot(*cop) < 0.002
    assert np.hypot(*(cop_sensor - cop)) < 0.004
    area, cop, cop_sensor, _fn = pressed(10.0, 0.0, "disc")
    assert area < 0.5
    assert cop[0] > 0.8 * DISC_RADIUS_M  # on the rim's +x side, the one the slope raises
    assert abs(cop[1]) < 0.005
    assert np.hypot(*(cop_sensor - cop)) < 0.006


def test_the_sprung_disc_conforms_to_a_small_tilt_and_bears_on_its_rim_at_steep_tilts() -> None:
    """The default face: each element on its own spring. Aligned it bears everywhere; 20° off
    (``steep_tilt``'s table, 15° beyond the mount) on its rim; 10° off it gives (5° beyond the
    mount is 5 mm over the disc: the springs take it, 0.57 of the face bears)."""
    area, cop, cop_sensor, fn = pressed(0.0, 0.0, "disc", SPRUNG)
    assert area == 1.0 and fn > 2.0
    assert np.hypot(*cop) < 0.002
    assert np.hypot(*(cop_sensor - cop)) < 0.004
    assert 0.5 < pressed(10.0, 0.0, "disc", SPRUNG)[0] < 1.0
    area, cop, cop_sensor, _fn = pressed(20.0, 0.0, "disc", SPRUNG)
    assert area < 0.5
    assert cop[0] > 0.8 * DISC_RADIUS_M
    assert abs(cop[1]) < 0.005
    assert np.hypot(*(cop_sensor - cop)) < 0.006


def press_down(cell: WipingCell) -> None:
    """Press the face 4 mm below the flat table's work point for 0.5 s, the tool pointing down."""
    wp = SurfaceParams().work_point
    _, rot = cell.ik.site_pose(cell.ik.frame_site_id)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(9))
    for _ in range(round(0.5 / cell.task_dt)):
        cell.set_target(wp - np.array([0.0, 0.0, 0.004]), np.zeros(3), quat)
        cell.step_task()


def test_the_fast_reads_agree_with_the_general_one() -> None:
    cell = WipingCell(CellConfig(scene=SceneParams(tool=ToolParams(pad="flat"))))
    patch = ContactPatch(cell.model, cell.data)
    assert patch._fast  # every contact of the elements is a condim-3 pyramid
    press_down(cell)
    con, d = cell.data.contact, cell.data
    elem = patch._pair[con.geom @ patch._key]
    assert int(elem.max()) < patch.n  # only the elements touch: the rows' read applies
    fn_rows = patch._read_rows(int(con.efc_address[0]), d.ncon)
    assert fn_rows is not None
    fn_fast = patch._read_fast(con, elem)
    fn_any = patch._read_any(con, elem)
    np.testing.assert_allclose(fn_rows, fn_any, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fn_fast, fn_any, rtol=1e-12, atol=1e-12)
    assert patch._read_rows(int(con.efc_address[0]) + 1, d.ncon) is None
    patch.update()
    assert np.all(patch.forces > 0.0) and d.ncon >= patch.n
    assert patch.mask == (1 << patch.n) - 1 and patch.fraction == 1.0


@pytest.mark.parametrize("shape", ["rectangle", "disc"])
@pytest.mark.parametrize("tilt_deg", [0.0, 10.0])
def test_the_compiled_patch_is_the_numpy_one(tilt_deg: float, shape: str) -> None:
    """``ContactPatch.update`` (the extension's ``contact_patch``) against its NumPy twin on the
    same contacts: an aligned face, and one on its edge."""
    _cell, patch = press(tilt_deg, 0.0, shape)
    assert patch.compiled
    patch.update()
    compiled = (patch.forces.copy(), patch.cop.copy(), patch.fraction, patch.mask)
    patch.update_python()
    np.testing.assert_array_equal(compiled[0], patch.forces)  # the same sums, in the same order
    np.testing.assert_allclose(compiled[1], patch.cop, rtol=1e-9, atol=1e-12)
    assert (compiled[2], compiled[3]) == (patch.fraction, patch.mask)
    assert 0.0 < patch.fraction <= 1.0 and (patch.fraction == 1.0) == (tilt_deg == 0.0)


def test_the_compiled_patch_reads_elliptic_cones_as_the_numpy_one() -> None:
    """With elliptic cones each contact's normal force is its first row (``_read_any``)."""
    cell = WipingCell(CellConfig(scene=SceneParams(tool=ToolParams(pad="flat"))))
    cell.model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    patch = ContactPatch(cell.model, cell.data)
    assert patch._elliptic and not patch._fast
    press_down(cell)
    patch.update()
    compiled = (patch.forces.copy(), patch.cop.copy(), patch.fraction, patch.mask)
    patch.update_python()
    assert np.all(patch.forces > 0.0)
    np.testing.assert_array_equal(compiled[0], patch.forces)
    np.testing.assert_allclose(compiled[1], patch.cop, rtol=1e-9, atol=1e-12)
    assert (compiled[2], compiled[3]) == (patch.fraction, patch.mask)


@pytest.mark.parametrize(("shape", "stiffness"), [("rectangle", RIGID), ("disc", SPRUNG)])
def test_a_slightly_turned_face_presses_with_its_tilt_stiffness(
    shape: str, stiffness: float
) -> None:
    """Eq. (29)'s model of the face: turned by ε against the table and bearing on its whole
    area, it presses with the moment c_x F_n = k_x ε of the mount in series with the elements
    (:meth:`FaceLayout.tilt_stiffness`): for the sprung disc 0.70 N m/rad, not the mount's 2."""
    cell, patch = press(0.0, 2.0, shape, stiffness)
    assert patch.fraction == 1.0
    axis = cell.tool_axis()
    eps = math.atan2(-axis[0], -axis[2])  # the tool's turn about y, the face's against the table
    fn = float(patch.forces.sum())
    k_x, _ = face_layout(shape).tilt_stiffness(
        ToolParams().face_tilt_stiffness_nm_per_rad, stiffness
    )
    assert abs(patch.cop[0]) * fn == pytest.approx(k_x * abs(eps), rel=0.15)
