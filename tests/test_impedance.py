"""Cartesian impedance (wiping.control.impedance): gravity compensation, rendered stiffness,
damping from Λ, nullspace projectors, torque limits, parameters."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wiping.cell import CellConfig, WipingCell
from wiping.control.impedance import (
    CartesianImpedance,
    ImpedanceParams,
    damping_from_ratio,
    nullspace_projector_t,
    orientation_error_map,
    task_inertia,
)
from wiping.errors import ConfigError
from wiping.scene.builder import SceneParams, build_model

from helpers import tcp_pos


def _home_data() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = build_model(SceneParams())
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.mark.parametrize("robot", ["iiwa14", "lwr4"])
def test_gravity_compensation_holds_home(robot: str) -> None:
    """Issue 2: a fixed target at home drifts < 1 mm over 5 s."""
    cell = WipingCell(CellConfig(scene=SceneParams(robot=robot)))
    start = tcp_pos(cell)
    target = cell.ik.site_pose(cell.ik.frame_site_id)[0].copy()
    drift = 0.0
    for _ in range(round(5.0 / cell.task_dt)):
        cell.set_target(target)
        cell.step_task()
        drift = max(drift, float(np.linalg.norm(tcp_pos(cell) - start)))
    assert drift < 1e-3


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_static_offset_renders_the_stiffness(axis: int) -> None:
    """Issue 2: a 1 cm static offset in free space gives 0.01 K within 3 % (per axis).

    A force of 0.01 K_i pushes the tool (below the F/T sensor) along axis i; at rest the TCP sits
    1 cm off its setpoint and the impedance wrench balances the push.
    """
    cell = WipingCell(CellConfig())
    target = cell.ik.site_pose(cell.ik.frame_site_id)[0].copy()
    k = cell.config.control.stiffness_n_per_m[axis]
    push = np.zeros(3)
    push[axis] = 0.01 * k
    cell.apply_tool_force(push)
    for _ in range(round(3.0 / cell.task_dt)):
        cell.set_target(target)
        cell.step_task()
    offset = tcp_pos(cell) - target
    assert abs(offset[axis] - 0.01) <= 0.03 * 0.01
    others = [i for i in range(3) if i != axis]
    assert np.all(np.abs(offset[others]) < 3e-4)
    # the commanded wrench: F = K e (at rest the damping term vanishes)
    assert abs(-cell.impedance.F[axis] - 0.01 * k) <= 0.03 * 0.01 * k


def test_damping_and_projectors_match_their_definitions() -> None:
    model, data = _home_data()
    for kind in ("dynamic", "pseudoinverse"):
        params = ImpedanceParams(
            projector=kind, damping_ratio=0.8, rot_damping_ratio=1.2, lambda_regularization=0.0
        )
        imp = CartesianImpedance(model, data, params)
        imp.update_dynamics()
        J = np.zeros((6, model.nv))
        mujoco.mj_jacSite(model, data, J[:3], J[3:], model.site("tcp").id)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M)
        X = J @ np.linalg.inv(M)
        Lam = task_inertia(J, X, params.lambda_regularization)
        np.testing.assert_allclose(imp.Lambda, Lam, rtol=1e-9)
        np.testing.assert_allclose(Lam, np.linalg.inv(J @ np.linalg.solve(M, J.T)), rtol=1e-6)
        zeta = np.array([0.8] * 3 + [1.2] * 3)
        D = damping_from_ratio(params.stiffness, np.diag(Lam), zeta)
        np.testing.assert_allclose(imp.D, D, rtol=1e-9)
        np.testing.assert_allclose(D, 2 * zeta * np.sqrt(params.stiffness * np.diag(Lam)))
        NT = nullspace_projector_t(J, X, Lam, kind, params.lambda_regularization)
        # a projector that removes every task-space wrench
        np.testing.assert_allclose(NT @ J.T, 0.0, atol=1e-9)
        np.testing.assert_allclose(NT @ NT, NT, atol=1e-9)
        n = model.nu
        np.testing.assert_allclose(
            imp._NG[:, :n],
            NT[:n, :n] * params.nullspace_stiffness_nm_per_rad,
            rtol=1e-9,
            atol=1e-12,
        )
        dn = (
            2
            * params.nullspace_damping_ratio
            * np.sqrt(params.nullspace_stiffness_nm_per_rad * np.diag(M))
        )
        np.testing.assert_allclose(imp.nullspace_damping, dn[:n], rtol=1e-9)


def test_dynamic_projector_gives_no_task_acceleration() -> None:
    """With the dynamically consistent projector a posture torque does not accelerate the TCP."""
    model, data = _home_data()
    imp = CartesianImpedance(model, data, ImpedanceParams(lambda_regularization=0.0))
    imp.update_dynamics()
    J = imp.J.copy()
    X = imp._X.copy()  # J M⁻¹
    NT = nullspace_projector_t(J, X, imp.Lambda, "dynamic", 0.0)
    tau0 = np.random.default_rng(0).normal(size=model.nv)
    np.testing.assert_allclose(X @ (NT @ tau0), 0.0, atol=1e-9)
    np.testing.assert_allclose(imp._NG[:, :7], NT[:7, :7] * 10.0, atol=1e-9)


def test_orientation_error_map_is_sin_theta_times_axis() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, quat)
        w = rng.normal(size=3) * 0.01
        dq = np.zeros(4)
        mujoco.mju_axisAngle2Quat(dq, w / np.linalg.norm(w), float(np.linalg.norm(w)))
        dR = np.zeros(9)
        mujoco.mju_quat2Mat(dR, dq)
        R_ref = dR.reshape(3, 3) @ R.reshape(3, 3)
        e = orientation_error_map(R_ref) @ R
        theta = float(np.linalg.norm(w))
        np.testing.assert_allclose(e, np.sin(theta) * w / theta, atol=1e-12)


def test_torques_are_clipped_to_the_actuator_limits() -> None:
    model, data = _home_data()
    imp = CartesianImpedance(model, data, ImpedanceParams(stiffness_n_per_m=(1e5, 1e5, 1e5)))
    x = data.site_xpos[model.site("tcp").id] + np.array([1.0, -1.0, 1.0])
    imp.reference.set_reference(x, np.eye(3), np.zeros(6), data.qpos[:7], np.zeros(7))
    imp.update_dynamics()
    tau = imp.compute()
    lo, hi = model.actuator_ctrlrange.T
    assert np.all(tau >= lo) and np.all(tau <= hi)
    assert np.any(np.isclose(np.abs(tau), hi))
    np.testing.assert_array_equal(data.ctrl, tau)


def test_compute_renders_k_e_minus_d_velocity_error() -> None:
    model, data = _home_data()
    params = ImpedanceParams(nullspace_stiffness_nm_per_rad=0.0, feedforward=False)
    imp = CartesianImpedance(model, data, params)
    imp.update_dynamics()
    x = data.site_xpos[model.site("tcp").id].copy()
    R = data.site_xmat[model.site("tcp").id].reshape(3, 3).copy()
    xd_ref = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.2])
    imp.reference.set_reference(
        x + np.array([0.0, 0.002, 0.0]), R, xd_ref, data.qpos[:7], np.zeros(7)
    )
    imp.compute()
    expected = params.stiffness * np.array([0.0, 0.002, 0.0, 0.0, 0.0, 0.0]) + imp.D * xd_ref
    np.testing.assert_allclose(imp.F, expected, atol=1e-9)
    np.testing.assert_allclose(imp.tau, (imp.J.T @ imp.F)[:7] + data.qfrc_bias[:7], atol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"stiffness_n_per_m": (1000.0, -5.0, 2000.0)},
            "stiffness_n_per_m must be in [10, 1e+06], got -5",
        ),
        (
            {"stiffness_n_per_m": (1000.0, 1000.0, 0.0)},
            "stiffness_n_per_m must be in [10, 1e+06], got 0",
        ),
        (
            {"rot_stiffness_nm_per_rad": (1.0, 1.0)},
            "rot_stiffness_nm_per_rad must have 3 elements, got 2",
        ),
        ({"damping_ratio": -0.1}, "damping_ratio must be in [0, 10], got -0.1"),
        ({"rot_damping_ratio": 11.0}, "rot_damping_ratio must be in [0, 10], got 11"),
        (
            {"nullspace_stiffness_nm_per_rad": -1.0},
            "nullspace_stiffness_nm_per_rad must be in [0, 10000], got -1",
        ),
        ({"nullspace_damping_ratio": 20.0}, "nullspace_damping_ratio must be in [0, 10], got 20"),
        ({"projector": "svd"}, "projector must be one of 'dynamic', 'pseudoinverse', got 'svd'"),
        ({"lambda_regularization": -1e-3}, "lambda_regularization must be in [0, 1], got -0.001"),
        ({"feedforward": 1}, "feedforward must be true or false, got 1"),
    ],
)
def test_bad_impedance_params(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        ImpedanceParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


def test_linearized_law_is_exact_at_the_first_step_and_close_after() -> None:
    """The default torque law: at a tick's first physics step it is the exact law (to rounding);
    at the other steps it is within 0.1 N m of it while wiping in contact (measured 0.03 N m,
    docs/simulation.md section 6), with torques of tens of N m. (The Python loop: its
    compute_linearized is the one wrapped here; the compiled loop runs the same law.)"""
    from wiping.benchmarks.cell import _approach, _target, _wiping_cell

    cell, centre = _wiping_cell(physics_loop="python")
    _approach(cell, centre, 1.5)
    imp, first, later, size = cell.impedance, [], [], []
    linearized = imp.compute_linearized

    def both() -> np.ndarray:
        exact = np.array(imp.compute())
        lin = linearized()
        err = float(np.max(np.abs(np.clip(lin, imp.lo, imp.hi) - exact)))
        (first if imp._i == 1 else later).append(err)
        size.append(float(np.max(np.abs(exact))))
        return lin

    imp.compute_linearized = both  # type: ignore[method-assign]
    tgt = np.zeros(3)
    for i in range(250):  # 1 s of the stroke
        cell.set_target(_target(centre, (i + 1) * cell.task_dt, tgt))
        cell.step_task()
    assert len(first) == 250 and len(later) == 750
    assert max(first) < 1e-9
    assert max(later) < 0.1
    assert min(size) > 10.0
