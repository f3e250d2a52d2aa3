"""The demonstrated stroke: bounds, periodicity and exact derivatives."""

import numpy as np
import pytest

from wiping import ConfigError
from wiping.person.demonstration import Demonstration


def test_stroke_bounds_and_periodicity() -> None:
    d = Demonstration(period_s=2.0, stroke_m=0.12, center=(0.55, 0.0))
    t = np.linspace(0.0, 2.0, 2001)
    pos, _, _ = d.sample(t)
    assert pos[:, 0].max() == pytest.approx(0.67, abs=1e-4)
    assert pos[:, 0].min() >= 0.43 - 1e-9
    np.testing.assert_allclose(pos[0], pos[-1], atol=1e-12)


@pytest.mark.parametrize("variability", [0.0, 0.05])
def test_derivatives_match_finite_differences(variability: float) -> None:
    d = Demonstration(variability=variability, seed=3)
    t = np.linspace(0.0, 4.0, 40001)
    pos, vel, acc = d.sample(t)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(pos[:, 0], h)[5:-5], vel[5:-5, 0], atol=1e-5)
    np.testing.assert_allclose(np.gradient(vel[:, :2], h, axis=0)[5:-5], acc[5:-5, :2], atol=1e-4)


def test_bad_demonstration() -> None:
    with pytest.raises(ConfigError, match=r"^period_s must be > 0, got 0$"):
        Demonstration(period_s=0.0)


@pytest.mark.parametrize("variability", [0.0, 0.05])
def test_at_phase_is_sample_at_constant_tempo(variability: float) -> None:
    d = Demonstration(period_s=2.4, variability=variability, seed=4)
    for t in (0.0, 0.37, 1.9, 7.1):
        want = d.sample(t)
        got = d.at_phase(d.omega * t, d.omega, 0.0)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_at_phase_follows_a_changing_tempo() -> None:
    """θ(t) = 2 t + 0.3 t²: the chain rule's velocity and acceleration match the differences."""
    d = Demonstration(variability=0.05, seed=1)
    h = 1e-4
    t = np.arange(0.0, 3.0, h)
    rows = [d.at_phase(2 * ti + 0.3 * ti * ti, 2 + 0.6 * ti, 0.6) for ti in t]
    pos, vel, acc = (np.array([r[i] for r in rows]) for i in range(3))
    np.testing.assert_allclose(np.gradient(pos[:, :2], h, axis=0)[5:-5], vel[5:-5, :2], atol=1e-5)
    np.testing.assert_allclose(np.gradient(vel[:, :2], h, axis=0)[5:-5], acc[5:-5, :2], atol=1e-4)


def test_nominal_x_is_the_stroke_without_variation() -> None:
    d = Demonstration(period_s=2.0, variability=0.1, seed=2)
    plain = Demonstration(period_s=2.0)
    theta = np.linspace(0.0, 2 * np.pi, 50)
    np.testing.assert_allclose(d.nominal_x(theta), plain.sample(theta / np.pi)[0][:, 0], atol=1e-15)
