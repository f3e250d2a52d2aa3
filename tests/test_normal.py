"""wiping.adaptation.normal: the orientation section, the tilt of eq. (23) and the normal estimate
of eqs. (20)–(22), on synthetic contact forces (seeded noise)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.adaptation.normal import (
    NormalEstimator,
    OrientationParams,
    contact_velocity,
    estimate_delay,
    normal_from_tilt,
    normal_rate,
    tilt_from_normal,
    tilt_quat,
)
from wiping.errors import ConfigError

DT = 0.004
TILT = math.radians(20.0)
N_TILT = np.array([math.sin(TILT), 0.0, math.cos(TILT)])
DOWN_SLOPE = np.array([math.cos(TILT), 0.0, -math.sin(TILT)])  # tangent along the stroke


def quat_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(min(1.0, float(a @ b))))


def stroke(k: int, speed: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """The sliding velocity of a 0.5 Hz stroke along the slope, with a small sideways part."""
    t = k * DT
    v = speed * math.cos(math.pi * t) * DOWN_SLOPE + np.array([0.0, 0.05 * math.sin(2 * t), 0.0])
    return v, v / max(np.linalg.norm(v), 1e-12)


def contact_force(v_dir: np.ndarray, normal_n: float = 6.0, mu: float = 0.3) -> np.ndarray:
    """Eq. (20): the normal reaction plus Coulomb friction against the sliding direction."""
    return normal_n * N_TILT - mu * normal_n * v_dir


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"follow": True},
            "follow must be false with normal = 'z' (the tool follows the estimated normal: "
            "normal = 'estimated'), got true",
        ),
        (
            {"normal": "estimated", "compare": True},
            "compare must be false with follow = false (it adds the runs without following), got "
            "true",
        ),
        ({"normal": "surface"}, "normal must be one of 'z', 'estimated', got 'surface'"),
        (
            {"normal": "estimated", "placement": "vertical"},
            "placement must be one of 'normal', 'column', got 'vertical'",
        ),
        ({"filter_hz": 0.0}, "filter_hz must be in [0.1, 100], got 0"),
        ({"min_force_n": 30.0}, "min_force_n must be in (0, 20], got 30"),
        ({"max_tilt_deg": 90.0}, "max_tilt_deg must be in (0, 60], got 90"),
        ({"max_tilt_rate_deg_s": 0.0}, "max_tilt_rate_deg_s must be in (0, 2000], got 0"),
        ({"follow": 1}, "follow must be true or false, got 1"),
    ],
)
def test_bad_orientation_settings(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        OrientationParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


def test_defaults_keep_world_z() -> None:
    o = OrientationParams()
    assert (o.normal, o.follow, o.compare, o.estimated) == ("z", False, False, False)


@pytest.mark.parametrize("n", [N_TILT, np.array([0.1, -0.3, 0.9]), np.array([0.0, 0.0, 1.0])])
def test_tilt_round_trip_and_quaternion_points_z_along_the_normal(n: np.ndarray) -> None:
    n = n / np.linalg.norm(n)
    rx, ry = tilt_from_normal(n)
    np.testing.assert_allclose(normal_from_tilt(rx, ry), n, atol=1e-12)
    q = tilt_quat(rx, ry)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(quat_matrix(q) @ [0.0, 0.0, 1.0], n, atol=1e-12)
    # the smallest rotation: no twist about z (its axis lies in the x-y plane)
    assert q[3] == 0.0
    assert math.hypot(rx, ry) == pytest.approx(math.acos(n[2]), abs=1e-12)


def test_normal_rate_is_the_derivative_of_eq_23a() -> None:
    r, rd, h = np.array([0.2, -0.3]), np.array([0.5, 0.7]), 1e-6
    numeric = (normal_from_tilt(*(r + h * rd)) - normal_from_tilt(*(r - h * rd))) / (2 * h)
    np.testing.assert_allclose(normal_rate(*r, *rd), numeric, atol=1e-8)
    np.testing.assert_allclose(normal_rate(0.0, 0.0, 0.5, 0.7), [0.7, -0.5, 0.0], atol=1e-12)


def test_contact_velocity_adds_the_spin_at_the_contact_point() -> None:
    omega = np.array([0.0, 2.0, 0.0])
    v = contact_velocity(np.zeros(3), omega, np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.025)
    np.testing.assert_allclose(v, np.cross(omega, [0.0, 0.0, -0.025]))


def test_estimate_delay_sums_the_group_delays() -> None:
    o = OrientationParams(filter_hz=5.0, reference_hz=5.0)
    tau = 1 / (2 * math.pi * 5) + 2 / (2 * math.pi * 5)
    assert estimate_delay(o, None) == pytest.approx(tau)
    assert estimate_delay(o, 20.0) == pytest.approx(tau + 1 / (2 * math.pi * 20))


def run_estimator(
    ticks: int, noise_n: float = 0.0, mu: float = 0.3, lift: range = range(0)
) -> tuple[NormalEstimator, list[float], list[bool]]:
    est = NormalEstimator(OrientationParams(normal="estimated"), DT)
    rng = np.random.default_rng(7)
    errors, contact = [], []
    for k in range(ticks):
        v, u = stroke(k)
        f = np.zeros(3) if k in lift else contact_force(u, mu=mu)
        f = f + noise_n * rng.standard_normal(3)
        est.update(f, v)
        errors.append(angle_deg(est.normal, N_TILT))
        contact.append(est.in_contact)
    return est, errors, contact


@pytest.mark.parametrize("mu", [0.0, 0.3, 0.8])
def test_the_tilt_is_found_from_vertical_whatever_the_friction(mu: float) -> None:
    """Starting from world z on a 20° slope (the fixed point a projected sliding velocity would
    have): within one stroke period the estimate is on the true normal."""
    _, errors, _ = run_estimator(500, mu=mu)
    assert errors[0] > 15.0
    assert max(errors[250:]) < 0.05


def test_filtered_noise_of_half_a_newton_costs_about_two_degrees() -> None:
    """0.5 N per axis and tick (the sensor's σ = 0.5 N per 1 ms sample is ≈ 0.12 N after its
    20 Hz filter: this is four times that) at 6 N of normal force."""
    _, errors, _ = run_estimator(2000, noise_n=0.5)
    rms = math.sqrt(float(np.mean(np.square(errors[500:]))))
    assert rms < 2.5


def test_contact_loss_holds_the_last_estimate() -> None:
    _, errors, contact = run_estimator(700, lift=range(500, 550))
    assert not any(contact[500:550])
    assert all(contact[300:500]) and all(contact[560:])
    assert max(errors[500:560]) < 0.05  # held on the true normal through the loss


def test_no_sliding_holds_the_estimate() -> None:
    est = NormalEstimator(OrientationParams(normal="estimated"), DT)
    before = est.normal.copy()
    est.update(contact_force(DOWN_SLOPE), np.array([0.01, 0.0, 0.0]))  # below min_speed_m_s
    assert est.in_contact
    np.testing.assert_array_equal(est.normal, before)
    # a motion mostly along the estimated normal is no sliding direction either
    est.update(contact_force(DOWN_SLOPE), np.array([0.05, 0.0, 0.2]))
    np.testing.assert_array_equal(est.normal, before)


def test_tilt_is_limited_to_max_tilt_deg() -> None:
    o = OrientationParams(normal="estimated", max_tilt_deg=10.0, filter_hz=100.0)
    est = NormalEstimator(o, DT)
    for k in range(200):
        v, u = stroke(k)
        est.update(contact_force(u), v)
    assert math.degrees(math.acos(est.normal[2])) == pytest.approx(10.0, abs=1e-9)
    assert np.linalg.norm(est.normal) == pytest.approx(1.0)
