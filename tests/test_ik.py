"""Task-space IK with mink (wiping.control.ik): stroke tracking in free space, limits, the frozen
sponge, parameters (the bounded-QP backend against mink.solve_ik: test_ik_qp.py)."""

from __future__ import annotations

import numpy as np
import pytest

from wiping.cell import CellConfig, ControlParams, WipingCell
from wiping.control.ik import IKParams, TaskIK
from wiping.errors import ConfigError
from wiping.scene.builder import SceneParams, build_model
from wiping.scene.robots import get_robot

from helpers import IK_FREQ_HZ, ik_stroke, joint_state, task_ik


@pytest.mark.parametrize("robot", ["iiwa14", "lwr4"])
def test_free_space_stroke_is_tracked_within_limits(robot: str) -> None:
    """Issue 2: in free space the tool tip follows a 0.5 Hz ±0.12 m stroke within 2 mm; joint
    position and velocity limits are never exceeded. The stroke needs 97 % of the iiwa's elbow
    rating, so the IK may use 98 % here (at the default 95 % its reference saturates at the
    stroke's centre: 2.3 mm)."""
    control = ControlParams(ik=IKParams(velocity_scale=0.98))
    cell = WipingCell(CellConfig(scene=SceneParams(robot=robot), control=control))
    spec = get_robot(robot)
    q_min, q_max = np.array(spec.q_min), np.array(spec.q_max)
    qd_max = np.array(spec.qd_max)
    centre = cell.ik.site_pose(cell.ik.frame_site_id)[0] + np.array([0.0, 0.0, 0.03])
    cell.move_to(centre, 1.0)
    # three periods from the stroke's centre, the amplitude ramped in over the first one
    T = cell.task_dt
    err = []
    for k in range(round(3.0 / IK_FREQ_HZ / T)):
        t = (k + 1) * T
        ramp = min(1.0, t * IK_FREQ_HZ)
        target = centre + ramp * (ik_stroke(centre, t) - centre)
        cell.set_target(target)
        cell.step_task()
        q, qd = joint_state(cell)
        q_ref, qd_ref = np.array(cell.ik.q), np.array(cell.ik.qd_ref)
        assert np.all(q > q_min) and np.all(q < q_max)
        assert np.all(q_ref > q_min) and np.all(q_ref < q_max)
        assert np.all(np.abs(qd_ref) <= qd_max + 1e-9)
        assert np.all(np.abs(qd) <= qd_max)
        if t * IK_FREQ_HZ > 1.0:  # after the first period
            err.append(float(np.linalg.norm(cell.tool_tip_pos() - target)))
    assert max(err) < 2e-3


def test_velocity_limit_spreads_a_jump_and_the_sponge_stays_frozen() -> None:
    spec = get_robot("iiwa14")
    ik = task_ik(velocity_scale=0.5)
    model = ik.model
    start = np.array(ik.site_pose(ik.frame_site_id)[0])
    target = start + np.array([0.0, 0.15, 0.0])
    dt = 0.004
    qd_max = 0.5 * np.array(spec.qd_max)
    saturated = 0
    for _ in range(200):
        qd = ik.solve(target, None, dt).qd
        assert np.all(np.abs(qd) <= qd_max + 1e-9)
        saturated += int(np.any(np.abs(qd) > qd_max - 1e-6))
        assert ik.cfg.data.qpos[model.joint("sponge_joint").qposadr[0]] == 0.0
    assert saturated >= 3  # the jump could not be closed in one tick
    np.testing.assert_allclose(ik.site_pose(ik.frame_site_id)[0], target, atol=1e-6)


def test_default_orientation_keeps_the_tool_pointing_down() -> None:
    ik = task_ik()
    centre = np.array(ik.site_pose(ik.frame_site_id)[0])
    for k in range(300):
        ik.solve(ik_stroke(centre, k * 0.004) if k else centre, None, 0.004)
        z_axis = ik.site_pose(ik.frame_site_id)[1][:, 2]
        assert z_axis[2] < -0.9999


def test_configuration_limit_holds_for_an_unreachable_target() -> None:
    spec = get_robot("iiwa14")
    ik = task_ik()
    far = np.array([1.5, 0.8, 0.2])
    for _ in range(500):
        ik.solve(far, None, 0.004)
        assert np.all(ik.q >= np.array(spec.q_min)) and np.all(ik.q <= np.array(spec.q_max))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"position_cost": -1.0}, "position_cost must be >= 0, got -1"),
        ({"posture_cost": -1e-3}, "posture_cost must be >= 0, got -0.001"),
        ({"limit_gain": 0.0}, "limit_gain must be in (0, 1], got 0"),
        ({"velocity_scale": 1.5}, "velocity_scale must be in (0, 1], got 1.5"),
        ({"solver": "osqp"}, "solver must be one of 'daqp', got 'osqp'"),
        ({"backend": "scipy"}, "backend must be one of 'bounds', 'solve_ik', got 'scipy'"),
    ],
)
def test_bad_ik_params(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        IKParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


def test_the_reference_is_a_value() -> None:
    """The IK returns copies: a later step does not change an earlier reference."""
    ik = task_ik()
    centre = ik.site_pose(ik.frame_site_id)[0]
    first = ik.solve(centre + np.array([0.01, 0.0, 0.0]), None, 0.004)
    q_first = first.q.copy()
    ik.solve(centre + np.array([0.02, 0.0, 0.0]), None, 0.004)
    np.testing.assert_array_equal(first.q, q_first)
    assert not np.array_equal(first.q, ik.q)


def test_joint_lists_must_match() -> None:
    spec = get_robot("iiwa14")
    model = build_model(SceneParams())
    with pytest.raises(ConfigError) as exc:
        TaskIK(model, spec.joint_names, spec.qd_max[:6], spec.home, IKParams())
    assert str(exc.value) == "qd_max and home must have one entry per joint (7), got 6 and 7"
