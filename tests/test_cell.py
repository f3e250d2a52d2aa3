"""The wiping cell (wiping.cell): wiping without chatter, independence of cells, rates and other
configuration errors, the stability check, external inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.cell import CellConfig, ControlParams, WipingCell
from wiping.control.sensor import SensorParams
from wiping.errors import ConfigError, DivergenceError
from wiping.scene.builder import SceneParams
from wiping.scene.face import ELEMENT_RADIUS_M
from wiping.scene.tool import ToolParams

from helpers import in_contact, sponge_compression, tcp_pos

K_ENV = 3000.0
K_Z = 2000.0
TABLE_Z = 0.35
F0 = 6.0


def _contact_target() -> np.ndarray:
    """Work point at the commanded depth that presses with about F0."""
    return np.array([0.55, 0.0, TABLE_Z - F0 * (1.0 / K_ENV + 1.0 / K_Z)])


def _wipe(cell: WipingCell, periods: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """±0.12 m at 0.5 Hz along x at constant commanded depth, from contact; per task tick: time,
    true normal force, contact flag."""
    centre = _contact_target()
    cell.move_to(centre + np.array([0.0, 0.0, 0.01]), 1.0)
    cell.move_to(centre, 0.5)
    T = cell.task_dt
    n = round(periods * 2.0 / T)
    t = np.zeros(n)
    fz = np.zeros(n)
    touching = np.zeros(n, dtype=bool)
    for k in range(n):
        t[k] = (k + 1) * T
        cell.set_target(centre + np.array([0.12 * math.sin(math.pi * t[k]), 0.0, 0.0]))
        cell.step_task()
        fz[k] = cell.true_contact_force_world()[2]
        touching[k] = in_contact(cell)
    return t, fz, touching


@pytest.mark.parametrize("robot", ["iiwa14", "lwr4"])
def test_wiping_with_friction_keeps_contact_without_chatter(robot: str) -> None:
    """Issue 2: ±0.12 m at 0.5 Hz, μ = 0.3, constant commanded depth: in contact in >= 97 % of
    the samples and force standard deviation <= 1.5 N after the first period."""
    cell = WipingCell(CellConfig(scene=SceneParams(robot=robot, tool=ToolParams(friction=0.3))))
    t, fz, touching = _wipe(cell, 3.0)
    after = t > 2.0
    assert touching[after].mean() >= 0.97
    assert fz[after].std() <= 1.5
    assert 3.0 < fz[after].mean() < 9.0


def test_two_cells_in_one_process_are_independent() -> None:
    noisy = SensorParams(noise_std_n=0.2)
    a = WipingCell(CellConfig(sensor=noisy, seed=7))
    b = WipingCell(CellConfig(sensor=noisy, seed=7))
    lone = WipingCell(CellConfig(sensor=noisy, seed=7))
    tip = a.tool_tip_pos()
    forces_b, forces_lone = [], []
    for k in range(200):
        # a moves and is pushed; b and lone hold still, b interleaved with a
        a.set_target(tip + np.array([0.05 * math.sin(0.02 * k), 0.0, 0.0]))
        a.apply_tool_force(np.array([0.0, 3.0, 0.0]))
        a.step_task()
        b.set_target(tip)
        b.step_task()
        forces_b.append(b.measured_force_world())
    for _ in range(200):
        lone.set_target(tip)
        lone.step_task()
        forces_lone.append(lone.measured_force_world())
    np.testing.assert_array_equal(b.data.qpos, lone.data.qpos)
    np.testing.assert_array_equal(np.array(forces_b), np.array(forces_lone))
    assert np.linalg.norm(a.tool_tip_pos() - b.tool_tip_pos()) > 1e-3
    assert a.model is not b.model and a.data is not b.data


def test_hold_mode_and_other_rates_also_track() -> None:
    for kwargs in (
        {"setpoint_mode": "hold"},
        {"task_hz": 500.0},
        {"physics_hz": 2000.0},
        {"torque_law": "exact"},
    ):
        cell = WipingCell(CellConfig(control=ControlParams(**kwargs)))  # type: ignore[arg-type]
        ctl = cell.config.control
        assert cell.substeps == round(ctl.physics_hz / ctl.task_hz)
        goal = cell.tool_tip_pos() + np.array([0.05, 0.0, -0.01])
        cell.move_to(goal, 1.0)
        for _ in range(round(0.5 / cell.task_dt)):
            cell.set_target(goal)
            cell.step_task()
        assert np.linalg.norm(cell.tool_tip_pos() - goal) < 5e-4
        assert abs(cell.time - 1.5) < 1e-9


def test_reset_restores_home_and_clears_inputs() -> None:
    cell = WipingCell(CellConfig(scene=SceneParams(markers=True)))
    home = cell.tool_tip_pos()
    cell.apply_tool_force(np.array([0.0, 0.0, 5.0]))
    cell.set_marker(0, np.array([0.6, 0.1, 0.4]))
    cell.set_marker(1, np.array([0.6, 0.1, 0.42]))
    cell.move_to(home + np.array([0.0, 0.05, 0.0]), 0.5)
    np.testing.assert_allclose(cell.data.mocap_pos[0], [0.6, 0.1, 0.4])
    cell.reset()
    assert cell.time == 0.0
    np.testing.assert_allclose(cell.tool_tip_pos(), home, atol=1e-12)
    np.testing.assert_array_equal(cell.data.xfrc_applied, 0.0)
    np.testing.assert_array_equal(cell.measured_force_world(), 0.0)
    with pytest.raises(ConfigError, match=r"marker index must be in \[0, 1\], got 2"):
        cell.set_marker(2, np.zeros(3))


def test_sponge_compression_times_k_env_is_the_contact_force() -> None:
    cell = WipingCell(CellConfig())
    assert abs(sponge_compression(cell)) < 1e-9  # hanging free, no contact
    target = _contact_target()
    cell.move_to(target, 1.5)
    for _ in range(250):
        cell.set_target(target)
        cell.step_task()
    f = cell.true_contact_force_world()[2]
    assert in_contact(cell) and f > 3.0
    assert abs(cell.k_env * sponge_compression(cell) - f) < 0.02 * f
    assert cell.tool_tip_pos()[2] > tcp_pos(cell)[2]  # the pad is pushed toward the flange


# -- stability check ------------------------------------------------------------------------------


def test_force_over_the_safety_limit_raises() -> None:
    cell = WipingCell(CellConfig(safety_limit_n=20.0))
    target = _contact_target() - np.array([0.0, 0.0, 0.03])  # far too deep
    with pytest.raises(DivergenceError) as exc:
        cell.move_to(target, 2.0)
    assert exc.value.reason.startswith("measured contact force ")
    assert exc.value.reason.endswith(" N exceeds the safety limit of 20 N")


def test_non_finite_target_raises() -> None:
    cell = WipingCell(CellConfig())
    with pytest.raises(DivergenceError, match=r"non-finite target position \[nan, 0.0, 0.4\]"):
        cell.set_target(np.array([math.nan, 0.0, 0.4]))


def test_target_of_the_wrong_shape_is_rejected() -> None:
    cell = WipingCell(CellConfig())
    with pytest.raises(ConfigError) as exc:
        cell.set_target(np.zeros(2))
    assert str(exc.value) == "pos must have 3 elements, got shape (2,)"
    with pytest.raises(ConfigError) as exc:
        cell.set_target(np.zeros(3), vel=0.1)  # type: ignore[arg-type]
    assert str(exc.value) == "vel must have 3 elements, got shape ()"
    with pytest.raises(ConfigError) as exc:
        cell.set_target(np.zeros(3), quat=np.zeros(4))
    assert str(exc.value) == "quat must be a non-zero quaternion (w, x, y, z)"


@pytest.mark.parametrize("physics_loop", ["compiled", "python"])
def test_mujoco_warning_raises(physics_loop: str) -> None:
    cell = WipingCell(CellConfig(), physics_loop=physics_loop)
    cell.step_task()
    cell.data.qvel[1] = math.inf
    with pytest.raises(DivergenceError) as exc:
        cell.step_task()
    assert exc.value.reason == "MuJoCo warning mjWARN_BADQVEL (info 1)"


def test_unstable_gains_are_caught() -> None:
    """Torque saturation keeps the chattering arm bounded; the safety limit stops it."""
    cell = WipingCell(
        CellConfig(
            control=ControlParams(stiffness_n_per_m=(1e6, 1e6, 1e6), physics_hz=250.0),
            safety_limit_n=100.0,
        )
    )
    goal = cell.tool_tip_pos() + np.array([0.02, 0.0, 0.0])
    with pytest.raises(DivergenceError):
        for _ in range(500):
            cell.set_target(goal)
            cell.step_task()


# -- configuration errors -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"physics_hz": 0.0}, "physics_hz must be in [0.5, 20000], got 0"),
        ({"physics_hz": -1000.0}, "physics_hz must be in [0.5, 20000], got -1000"),
        ({"task_hz": 0.0}, "task_hz must be in [0.5, physics_hz (1000)], got 0"),
        ({"task_hz": -250.0}, "task_hz must be in [0.5, physics_hz (1000)], got -250"),
        ({"task_hz": 2000.0}, "task_hz must be in [0.5, physics_hz (1000)], got 2000"),
        ({"task_hz": 5e-324}, "task_hz must be in [0.5, physics_hz (1000)], got 4.94066e-324"),
        (
            {"task_hz": 300.0},
            "task_hz must divide physics_hz (1000) into a whole number of physics steps, "
            "got 300 (ratio 3.33333)",
        ),
        (
            {"setpoint_mode": "spline"},
            "setpoint_mode must be one of 'interpolate', 'hold', got 'spline'",
        ),
        ({"dynamics_every": 0}, "dynamics_every must be in [1, 1000], got 0"),
        (
            {"torque_law": "full"},
            "torque_law must be one of 'linearized', 'exact', got 'full'",
        ),
        ({"joint_speed_stop": 1}, "joint_speed_stop must be true or false, got 1"),
        ({"joint_speed_stop": "no"}, "joint_speed_stop must be true or false, got 'no'"),
        ({"joint_speed_grace_s": -0.001}, "joint_speed_grace_s must be in [0, 0.1], got -0.001"),
        ({"joint_speed_grace_s": 0.2}, "joint_speed_grace_s must be in [0, 0.1], got 0.2"),
        ({"joint_speed_grace_s": math.nan}, "joint_speed_grace_s must be finite, got nan"),
        ({"joint_speed_grace_s": "5ms"}, "joint_speed_grace_s must be a number, got '5ms'"),
        ({"ik": {"posture_cost": 1.0}}, "ik must be an IKParams, got dict"),
    ],
)
def test_bad_control_params(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        ControlParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"safety_limit_n": 0.0}, "safety_limit_n must be > 0, got 0.0"),
        ({"seed": -1}, "seed must be >= 0, got -1"),
        (
            {"control": {"stiffness_n_per_m": (1, 1, 1)}},
            "control must be of type ControlParams, got dict",
        ),
        (
            {"control": ControlParams(physics_hz=30.0, task_hz=30.0)},
            "sensor.filter_hz must be < control.physics_hz / 2 (15 Hz), got 20",
        ),
    ],
)
def test_bad_cell_config(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        CellConfig(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


def test_unknown_robot_is_rejected() -> None:
    with pytest.raises(ConfigError) as exc:
        CellConfig(scene=SceneParams(robot="ur5"))
    assert str(exc.value) == "robot must be one of 'iiwa14', 'lwr4', 'panda', got 'ur5'"


@pytest.mark.parametrize("pad", ["sphere", "flat"])
def test_tcp_twist_tool_axis_and_pad_centre_at_home(pad: str) -> None:
    """At rest at home: no twist, the tool points straight down, and the pad's centre (the
    sphere's; the flat face's middle element's) is its radius above the tool tip along the
    axis."""
    tool = ToolParams(pad=pad)
    cell = WipingCell(CellConfig(scene=SceneParams(tool=tool)))
    omega, v = cell.tcp_twist()
    np.testing.assert_allclose(omega, 0.0, atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(cell.tool_axis(), [0.0, 0.0, -1.0], atol=1e-5)
    r = tool.pad_radius_m if pad == "sphere" else ELEMENT_RADIUS_M
    np.testing.assert_allclose(
        cell.pad_center(), cell.tool_tip_pos() - r * cell.tool_axis(), atol=1e-9
    )


def test_tcp_twist_is_the_motion_of_the_tcp() -> None:
    """During a smooth 1 s move of 5 cm, the reported velocity matches the central difference of
    the tcp's positions at the neighbouring ticks."""
    cell = WipingCell(CellConfig())
    start = cell.tool_tip_pos()
    pos, vel = [], []
    ticks = 250
    for i in range(1, ticks + 1):
        s = i / ticks
        cell.set_target(start + np.array([0.05 * s * s * (3 - 2 * s), 0.0, 0.0]))
        cell.step_task()
        pos.append(tcp_pos(cell))
        vel.append(cell.tcp_twist()[1])
    p, v = np.array(pos), np.array(vel)
    fd = (p[2:] - p[:-2]) / (2 * cell.task_dt)
    assert np.max(np.abs(v[1:-1] - fd)) < 0.003  # m/s, against a peak of 0.075
    assert v[:, 0].max() > 0.06


def test_joint_speed_ratio_is_the_fastest_joint_against_its_rating() -> None:
    cell = WipingCell(CellConfig())
    qd_max = np.asarray(cell.robot.qd_max)
    assert cell.joint_speed_ratio() == 0.0  # at rest after reset
    cell.data.qvel[: cell.robot.ndof] = 0.5 * qd_max
    cell.data.qvel[3] = -1.5 * qd_max[3]
    assert cell.joint_speed_ratio() == pytest.approx(1.5)
    cell.data.qvel[6] = -np.inf
    assert cell.joint_speed_ratio() == math.inf
    cell.data.qvel[5] = np.nan  # wherever it sits, a NaN velocity gives NaN
    assert math.isnan(cell.joint_speed_ratio())


def test_a_cell_without_the_visual_geoms_wipes_the_same_to_the_bit() -> None:
    """``visual=False`` (the runner's choice when nothing renders): 1 s of wiping in contact
    gives the same true force and state at every tick as the full model."""
    runs = []
    for visual in (True, False):
        cell = WipingCell(
            CellConfig(scene=SceneParams(tool=ToolParams(friction=0.3))), visual=visual
        )
        assert cell.visual is visual
        _, fz, touching = _wipe(cell, 0.5)
        runs.append((fz, np.concatenate([cell.data.qpos, cell.data.qvel])))
        ngeom = cell.model.ngeom
    assert touching.all()
    assert ngeom < 45
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
