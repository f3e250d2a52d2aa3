"""The "bounds" backend's QP (wiping.control.ik_qp): TaskIK with it against mink.solve_ik."""

from __future__ import annotations

import math

import numpy as np

from wiping.control.ik import IKParams, TaskIK
from wiping.scene.builder import SceneParams, build_model
from wiping.scene.robots import get_robot

STROKE_M = 0.12
FREQ_HZ = 0.5


def _ik(robot: str = "iiwa14", **kwargs: object) -> TaskIK:
    """An IK on a fresh scene of ``robot``, with its spec's joints, limits and home."""
    spec = get_robot(robot)
    model = build_model(SceneParams(robot=robot))
    return TaskIK(model, spec.joint_names, spec.qd_max, spec.home, IKParams(**kwargs))  # type: ignore[arg-type]


def _stroke(centre: np.ndarray, t: float) -> np.ndarray:
    return centre + np.array([STROKE_M * math.sin(2 * math.pi * FREQ_HZ * t), 0.0, 0.0])


def test_bounds_backend_matches_mink_solve_ik() -> None:
    fast = _ik()
    ref = _ik(backend="solve_ik")
    centre = np.array(fast.site_pose(fast.frame_site_id)[0]) + np.array([0.0, 0.0, 0.02])
    dt = 0.004
    for k in range(150):
        target = _stroke(centre, k * dt) if k > 20 else centre
        v_fast = fast.solve(target, None, dt).qd
        v_ref = ref.solve(target, None, dt).qd
        np.testing.assert_allclose(v_fast, v_ref, atol=1e-6)
    np.testing.assert_allclose(fast.q, ref.q, atol=1e-8)
