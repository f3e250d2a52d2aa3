"""The "bounds" backend's QP (wiping.control.ik_qp): TaskIK with it against mink.solve_ik."""

from __future__ import annotations

import numpy as np

from helpers import ik_stroke, task_ik


def test_bounds_backend_matches_mink_solve_ik() -> None:
    fast = task_ik()
    ref = task_ik(backend="solve_ik")
    centre = np.array(fast.site_pose(fast.frame_site_id)[0]) + np.array([0.0, 0.0, 0.02])
    dt = 0.004
    for k in range(150):
        target = ik_stroke(centre, k * dt) if k > 20 else centre
        v_fast = fast.solve(target, None, dt).qd
        v_ref = ref.solve(target, None, dt).qd
        np.testing.assert_allclose(v_fast, v_ref, atol=1e-6)
    np.testing.assert_allclose(fast.q, ref.q, atol=1e-8)
