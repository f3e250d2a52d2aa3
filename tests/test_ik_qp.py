"""The "bounds" backend's QP (wiping.control.ik_qp): TaskIK with it against mink.solve_ik."""

from __future__ import annotations

import numpy as np
import pytest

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


def test_a_turning_target_takes_minks_residuals_with_one_solve_a_tick(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A tool turning 1 mrad a tick (as one following a curved table does) is beyond the world
    form's tolerance: every tick solves mink's QP, once (the world form's QP is not solved when
    its residual is not kept), and the result is still mink's."""
    from wiping.adaptation.normal import tilt_quat
    from wiping.control.ik_qp import BoundsQP
    from wiping.runner.surface_frame import quat_mul

    solves = []
    real = BoundsQP.solve

    def counted(self: BoundsQP, dt: float) -> bool:
        solves.append(dt)
        return real(self, dt)

    monkeypatch.setattr(BoundsQP, "solve", counted)
    fast = task_ik()
    ref = task_ik(backend="solve_ik")
    centre = np.array(fast.site_pose(fast.frame_site_id)[0]) + np.array([0.0, 0.0, 0.02])
    dt = 0.004
    ticks = 100
    for k in range(ticks):
        quat = quat_mul(tilt_quat(0.0, 1e-3 * (k + 1)), fast.home_quat)
        v_fast = fast.solve(ik_stroke(centre, k * dt), quat, dt).qd
        v_ref = ref.solve(ik_stroke(centre, k * dt), quat, dt).qd
        np.testing.assert_allclose(v_fast, v_ref, atol=1e-6)
    assert fast.exact_solves == ticks
    assert len(solves) == ticks
