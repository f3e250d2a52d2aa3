"""The transformation system, eqs. (1)–(4): a frozen DMP's output is periodic; the coupling
term of eq. (15) enters inside Ω."""

from __future__ import annotations

import math

import numpy as np
from dmp_demo import CENTRE, DT, OMEGA, PER, demo, learn_and_record, learning_params
from hypothesis import given, settings
from hypothesis import strategies as st

from wiping.dmp import PeriodicDMP


# -------------------------------------------------------------------------- periodicity
def test_frozen_output_is_periodic_after_learning() -> None:
    dmp = PeriodicDMP(learning_params(), goal=CENTRE, omega=OMEGA)
    t = np.arange(3 * PER) * DT
    learn_and_record(dmp, t, *demo(t))
    dmp.set_mode([0, 1, 2], "repeat")
    w = dmp.weights.copy()
    ys = np.array([dmp.step(DT).copy() for _ in range(4 * PER)])
    assert np.array_equal(dmp.weights, w)
    assert np.abs(ys[3 * PER :] - ys[2 * PER : 3 * PER]).max() <= 1e-6


@settings(max_examples=30, deadline=None)
@given(
    n_dofs=st.integers(1, 3),
    n_kernels=st.integers(2, 40),
    width_factor=st.floats(0.5, 5.0),
    steps_per_period=st.integers(100, 500),
    omega=st.floats(0.5, 10.0),
    integrator=st.sampled_from(["euler", "exact"]),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_frozen_output_is_periodic(
    n_dofs: int,
    n_kernels: int,
    width_factor: float,
    steps_per_period: int,
    omega: float,
    integrator: str,
    seed: int,
) -> None:
    rng = np.random.default_rng(seed)
    params = learning_params(
        n_kernels=n_kernels,
        width_factor=width_factor,
        integrator=integrator,
    )
    dmp = PeriodicDMP(params, goal=rng.normal(size=n_dofs), omega=omega, phase=rng.uniform(0, 6))
    dmp.set_weights(rng.uniform(-2.0, 2.0, (n_dofs, n_kernels)))
    dmp.set_mode(range(n_dofs), "repeat")
    dt = 2 * math.pi / omega / steps_per_period
    ys = np.array([dmp.step(dt).copy() for _ in range(4 * steps_per_period)])
    last, before = ys[3 * steps_per_period :], ys[2 * steps_per_period : 3 * steps_per_period]
    assert np.abs(last - before).max() <= 1e-6


# ------------------------------------------------------------------ dynamics details
def test_coupling_term_enters_inside_omega() -> None:
    """A constant d in eq. (15) moves the equilibrium by d / (αz βz)."""
    dmp = PeriodicDMP(learning_params(), [0.0, 1.0], OMEGA)
    dmp.set_mode([0, 1], "repeat")
    for _ in range(3000):
        dmp.step(DT, coupling=np.array([1.6, -3.2]))
    np.testing.assert_allclose(dmp.y, [0.1, 0.8], atol=1e-9)
    np.testing.assert_allclose(dmp.yd, [0.0, 0.0], atol=1e-9)
