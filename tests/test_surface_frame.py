"""wiping.runner.surface_frame: eq. (25) (the target from the 5-DOF DMP), the orientation target,
and the normal estimate from a real cell (inertia compensation, contact loss)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.adaptation.base import Observation
from wiping.adaptation.normal import OrientationParams, normal_from_tilt, tilt_quat
from wiping.analysis.normal import angle_deg
from wiping.cell import CellConfig, WipingCell
from wiping.config.load import load_scenario
from wiping.runner.assembly import assemble, face_of
from wiping.runner.loop import ClosedLoop
from wiping.runner.stages import settle, warm_up
from wiping.runner.surface_frame import SurfaceFrame, quat_mul
from wiping.scene.builder import TCP_SITE
from wiping.scene.payload import tool_com_in_ft_frame, tool_mass
from wiping.scene.tool import ToolParams

H0 = 0.35
HOME = np.array([0.0, 0.0, 1.0, 0.0])  # 180° about y: the tool pointing down


def frame(follow: bool = True, placement: str = "column") -> SurfaceFrame:
    o = OrientationParams(normal="estimated", follow=follow, placement=placement)  # type: ignore[arg-type]
    return SurfaceFrame(o, H0, HOME, 0.025, 0.004)


def rotation(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_without_tilt_the_target_is_x_y_z() -> None:
    f = frame(follow=False)
    y, yd = np.array([0.6, 0.01, 0.34, 0.0, 0.0]), np.array([0.3, 0.0, -0.01, 0.0, 0.0])
    pos, vel = np.zeros(3), np.zeros(3)
    assert f.target(y, yd, pos, vel) is None
    np.testing.assert_allclose(pos, y[:3], atol=1e-15)
    np.testing.assert_allclose(vel, yd[:3], atol=1e-15)


@pytest.mark.parametrize("placement", ["normal", "column"])
def test_eq_25_places_the_offset_with_its_velocity(placement: str) -> None:
    """(25): along the learned normal from (x, y, h0); (25c): on the vertical through (x, y), by
    (z − h0) / n_z. Either velocity is the target's derivative along the DMP's motion."""
    f = frame(placement=placement)
    y = np.array([0.6, 0.01, 0.33, 0.05, 0.3])
    yd = np.array([0.3, 0.02, -0.01, 0.4, -0.8])
    pos, vel = np.zeros(3), np.zeros(3)
    quat = f.target(y, yd, pos, vel)
    n = normal_from_tilt(0.05, 0.3)
    if placement == "normal":
        expected = [0.6, 0.01, H0] + (0.33 - H0) * n
    else:
        expected = np.array([0.6, 0.01, H0 + (0.33 - H0) / n[2]])
        # the same unit gain along n as (25): the offset's component along n is z − h0
        assert float((expected - [0.6, 0.01, H0]) @ n) == pytest.approx(0.33 - H0, abs=1e-15)
    np.testing.assert_allclose(pos, expected, atol=1e-15)
    h = 1e-6
    p1, p0 = np.zeros(3), np.zeros(3)
    f.target(y + h * yd, yd, p1, np.zeros(3))
    f.target(y - h * yd, yd, p0, np.zeros(3))
    np.testing.assert_allclose(vel, (p1 - p0) / (2 * h), atol=1e-8)
    # the tool axis (the site's z, home: pointing down) points along −n
    assert quat is not None
    np.testing.assert_allclose(rotation(HOME)[:, 2], [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(rotation(quat)[:, 2], -n, atol=1e-12)


def test_quaternion_product() -> None:
    a = np.array([math.cos(0.2), math.sin(0.2), 0.0, 0.0])
    b = np.array([math.cos(0.3), 0.0, math.sin(0.3), 0.0])
    np.testing.assert_allclose(rotation(quat_mul(a, b)), rotation(a) @ rotation(b), atol=1e-12)


def test_free_air_estimate_is_held_and_the_force_compensated() -> None:
    """A real cell in free air, the tool swinging: no contact, n̂ stays world z, and the
    compensated force (26) is closer to zero than the sensor's."""
    cell = WipingCell(CellConfig())
    com = tool_com_in_ft_frame(cell.model)[2] - cell.model.site(TCP_SITE).pos[2]
    o = OrientationParams(normal="estimated", follow=True)
    f = SurfaceFrame(o, H0, HOME, 0.025, cell.task_dt, tool_mass(cell.model), com, 20.0)
    obs = Observation(0.0, cell.task_dt, 0.0, math.pi, np.zeros(3), 6.0, np.zeros(3))
    p0 = cell.tool_tip_pos() + np.array([0.0, 0.0, 0.05])
    cell.move_to(p0, 0.5)
    raw, comp = [], []
    for k in range(250):
        t = k * cell.task_dt
        x = p0 + np.array([0.1 * math.sin(math.pi * t), 0.0, 0.0])
        cell.set_target(x, np.array([0.1 * math.pi * math.cos(math.pi * t), 0.0, 0.0]))
        cell.step_task()
        obs.force = cell.measured_force_world()
        f.sense(cell, obs)
        if k > 50:
            raw.append(np.linalg.norm(obs.force))
            comp.append(np.linalg.norm(f.compensated))
        assert not obs.in_contact
    np.testing.assert_array_equal(obs.direction, [0.0, 0.0, 1.0])
    assert np.sqrt(np.mean(np.square(comp))) < 0.6 * np.sqrt(np.mean(np.square(raw)))


def test_in_free_air_the_compensated_wrench_of_the_turning_face_is_small() -> None:
    """Eq. (28) with the payload's inertia: the default disc in free air, the tool turning
    ±8° about y at 0.75 Hz (up to 3.1 rad/s²) while it moves along x: the moment about the face
    centre that the compensated wrench leaves is a fraction of the sensor's."""
    cell = WipingCell(CellConfig())
    com = tool_com_in_ft_frame(cell.model)[2] - cell.model.site(TCP_SITE).pos[2]
    o = OrientationParams(normal="estimated", follow=True)
    tool = ToolParams()
    face = face_of(tool, cell.model)
    assert face is not None
    lever = face.lever_m
    f = SurfaceFrame(
        o,
        H0,
        cell.ik.home_quat,
        0.005,
        cell.task_dt,
        tool_mass(cell.model),
        com,
        20.0,
        tool.normal_stiffness_n_per_m,
        face,
    )
    obs = Observation(0.0, cell.task_dt, 0.0, math.pi, np.zeros(3), 6.0, np.zeros(3))
    p0 = cell.tool_tip_pos() + np.array([0.0, 0.0, 0.05])
    cell.move_to(p0, 0.5)
    moments: list[list[float]] = [[], [], []]  # the sensor's, translation only, (28)
    for k in range(500):
        t = k * cell.task_dt
        w = 1.5 * math.pi
        x = p0 + np.array([0.03 * math.sin(w * t), 0.0, 0.0])
        quat = quat_mul(tilt_quat(0.0, math.radians(8.0) * math.sin(w * t)), cell.ik.home_quat)
        cell.set_target(x, np.array([0.03 * w * math.cos(w * t), 0.0, 0.0]), quat)
        cell.step_task()
        obs.force = cell.measured_force_world()
        f.sense(cell, obs)
        if k <= 100:
            continue
        fs, ts = cell.sensor.force_site, cell.sensor.torque_site
        a = tool_mass(cell.model) * (cell.sensor.xmat.T @ f._acc_tcp)  # m Rᵀ a, the tcp's
        cz = com + lever
        translated = (fs + a, ts + np.array([-cz * a[1], cz * a[0], 0.0]))
        for i, (fw, tw) in enumerate([(fs, ts), translated, f.contact_wrench(cell)]):
            about_face = tw[:2] + lever * np.array([fw[1], -fw[0]])  # τ − r × f, x and y
            moments[i].append(float(np.hypot(*about_face)))
    raw, translated_only, full = (float(np.sqrt(np.mean(np.square(m)))) for m in moments)
    assert raw > 0.02  # N m: 0.030, the tool's inertial moment, 5 mm of CoP at 6 N
    assert full < 0.4 * raw  # 0.0096
    assert full < 0.8 * translated_only  # 0.0134


def test_short_contact_loss_on_the_steep_tilt() -> None:
    """After six periods on the 20° tilt the normal DOF is frozen and its goal raised by 3 cm
    for 0.25 s (the pad leaves the table; no force on the sensor but the tool's own): the
    estimate holds, the tilt DOFs play their learned profile on, and contact comes back with the
    tool still on the normal."""
    sc = load_scenario("steep_tilt", ["task.periods=7", "orientation.compare=false"])
    parts = assemble(sc, "diff")
    loop = ClosedLoop(parts)
    settle(parts)
    warm_up(parts)
    for law in [*parts.laws, *parts.tilt_laws]:
        law.start(parts.dmp)
    per = parts.ticks_per_period
    goal = parts.dmp.goal
    rows = []
    for k in range(7 * per):
        lifted = 6 * per + 100 <= k < 6 * per + 162
        parts.dmp.goal = goal + (np.array([0.0, 0.0, 0.03, 0.0, 0.0]) if lifted else 0.0)
        parts.dmp.set_mode(2, "repeat" if lifted else "adapt")
        loop.tick(False)
        rows.append(parts.dmp.modes[3])
    s = loop.series.finish(sc.surface)
    n_true = s["normal_true"]
    fn = np.sum(s["force_true"] * n_true, axis=1)
    off = fn < 0.05
    assert off[6 * per : 7 * per].sum() >= 20  # the pad was off the table
    assert off[per : 6 * per].mean() < 0.01
    assert "repeat" in rows[6 * per : 7 * per] and rows[-1] == "learn"
    window = np.zeros(off.size, dtype=bool)
    window[6 * per + 100 : 6 * per + 170] = True
    lift = off & window  # the loss itself (touching down again, the pad bounces once or twice)
    # held; it moved by 2° in the last ticks before the loss, while the sensor's filtered force
    # lags the fading contact by about 8 ms (measured: 3.8° held, 1.7° before the lift)
    assert np.max(angle_deg(s["normal_est"][lift], n_true[lift])) < 5.0
    assert np.ptp(angle_deg(s["normal_est"][lift], n_true[lift])) < 1e-9
    # the learned tilt plays its profile on (measured: within 3.7° of the normal; the profile
    # itself, which follows the estimate's period-to-period scatter, has such errors near the
    # stroke's end) and moves smoothly
    learned = s["normal_dmp"][window]
    assert np.max(angle_deg(s["normal_dmp"][lift], n_true[lift])) < 5.0
    assert np.max(angle_deg(learned[1:], learned[:-1])) < 0.2
    last = slice(6 * per + 300, 7 * per)
    assert np.sqrt(np.mean(angle_deg(-s["tool_axis"][last], n_true[last]) ** 2)) < 2.0
    assert np.sqrt(np.mean(angle_deg(s["normal_est"][last], n_true[last]) ** 2)) < 2.0
