"""wiping.control.orientation: the quaternion slerp of the cell's move_to."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wiping.control.orientation import slerp


def _quat(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.array(axis, dtype=float), angle)
    return q


@pytest.mark.parametrize("s", [0.0, 0.25, 0.5, 1.0])
def test_slerp_turns_at_a_constant_rate_about_one_axis(s: float) -> None:
    """slerp(q0, q1, s) is q0 turned by s of the rotation to q1, about its axis, and unit."""
    q0, q1 = _quat((0.0, 0.0, 1.0), 0.3), _quat((0.0, 0.0, 1.0), 1.1)
    q = slerp(q0, q1, s)
    np.testing.assert_allclose(q, _quat((0.0, 0.0, 1.0), 0.3 + s * 0.8), atol=1e-15)
    assert float(q @ q) == pytest.approx(1.0, abs=1e-15)


def test_slerp_of_equal_quaternions_is_linear_and_exact() -> None:
    q = _quat((1.0, 2.0, 2.0), 0.7)
    np.testing.assert_array_equal(slerp(q, q, 0.4), q)
    assert math.isfinite(float(slerp(q, q * (1.0 + 1e-17), 0.5)[0]))
