"""The 2×3 step matrices of eqs. (1)–(2): semi-implicit Euler and the exact ZOH step."""

from __future__ import annotations

import numpy as np
import pytest

from wiping.dmp.integrators import euler_matrix, exact_matrix, step_matrix


def _expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (test reference)."""
    k = max(0, int(np.ceil(np.log2(max(np.abs(a).sum(axis=1).max(), 1e-300)))) + 4)
    b = a / 2.0**k
    term = np.eye(len(a))
    out = np.eye(len(a))
    for i in range(1, 30):
        term = term @ b / i
        out = out + term
    for _ in range(k):
        out = out @ out
    return out


def test_euler_is_z_first_then_y() -> None:
    tau, alpha, k = 0.01, 8.0, 16.0
    y, z, u = 0.3, -0.2, 1.5
    z1 = z + tau * (u - k * y - alpha * z)
    y1 = y + tau * z1
    s = euler_matrix(tau, alpha, k, np.zeros((2, 3)))
    np.testing.assert_allclose(s @ [y, z, u], [y1, z1], rtol=1e-15)


@pytest.mark.parametrize(
    ("alpha", "k"), [(8.0, 16.0), (48.0, 576.0), (8.0, 4.0), (8.0, 48.0), (2.0, 100.0)]
)
@pytest.mark.parametrize("tau", [1e-4, 0.01, 0.3, 2.0])
def test_exact_matches_the_augmented_exponential(alpha: float, k: float, tau: float) -> None:
    # d/ds [y, z, u] = [[0, 1, 0], [−k, −α, 1], [0, 0, 0]] [y, z, u]  (u held constant)
    m = np.array([[0.0, 1.0, 0.0], [-k, -alpha, 1.0], [0.0, 0.0, 0.0]])
    want = _expm(tau * m)[:2, :]
    got = exact_matrix(tau, alpha, k, np.zeros((2, 3)))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-13)


def test_exact_step_reaches_the_equilibrium() -> None:
    # constant input u: y → u / k, z → 0, for any step size
    s = step_matrix("exact", 5.0, 8.0, 16.0)
    x = np.array([0.0, 0.0])
    for _ in range(50):
        x = s @ np.array([x[0], x[1], 16.0 * 0.7])
    np.testing.assert_allclose(x, [0.7, 0.0], atol=1e-12)


def test_euler_converges_to_exact_at_first_order() -> None:
    alpha, k = 8.0, 16.0
    errs = []
    for tau in (0.02, 0.01):
        s_e, s_x = step_matrix("euler", tau, alpha, k), step_matrix("exact", tau, alpha, k)
        xe = xx = np.array([1.0, 0.0])
        for _ in range(round(1.0 / tau)):
            xe = s_e @ np.append(xe, 0.0)
            xx = s_x @ np.append(xx, 0.0)
        errs.append(np.abs(xe - xx).max())
    assert 1.7 < errs[0] / errs[1] < 2.3
