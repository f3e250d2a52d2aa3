"""Von Mises kernels, eq. (4): the allocation-free bank against the direct formula."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wiping.dmp import KernelBank, activations, kernel_centres
from wiping.dmp.kernels import forcing_from


def test_centres_equally_spaced_on_the_circle() -> None:
    c = kernel_centres(4)
    np.testing.assert_allclose(c, [0.0, math.pi / 2, math.pi, 3 * math.pi / 2])


def test_activation_peaks_at_its_centre() -> None:
    g = activations(kernel_centres(25)[7], 25, 62.5)
    assert g.argmax() == 7
    assert g[7] == 1.0
    # von Mises shape: exp(h (cos(Δ) − 1))
    assert math.isclose(g[8], math.exp(62.5 * (math.cos(2 * math.pi / 25) - 1.0)), rel_tol=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    phase=st.floats(-50.0, 50.0),
    n=st.integers(2, 60),
    width=st.floats(0.5, 200.0),
)
def test_bank_matches_direct_formula(phase: float, n: int, width: float) -> None:
    bank = KernelBank(n, width)
    got = bank.evaluate(phase).copy()
    want = np.exp(width * (np.cos(phase - kernel_centres(n)) - 1.0))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-300)


def test_bank_caches_on_phase() -> None:
    bank = KernelBank(10, 25.0)
    a = bank.evaluate(1.0)
    a_copy = a.copy()
    assert bank.evaluate(1.0) is a
    bank.evaluate(2.0)
    assert not np.array_equal(a, a_copy)  # the buffer is reused
    assert np.array_equal(bank.evaluate(1.0), a_copy)
    assert bank.gamma_row.shape == (1, 10)
    assert np.shares_memory(bank.gamma_row, bank.gamma)


def test_forcing_is_a_normalised_weighted_mean() -> None:
    g = activations(np.array([0.3, 2.0]), 8, 20.0)
    w = np.vstack([np.full(8, 2.0), np.arange(8.0)])
    f = forcing_from(g, w, r=0.5)
    np.testing.assert_allclose(f[:, 0], 1.0)  # constant weights give r·w
    np.testing.assert_allclose(f[:, 1], 0.5 * (g @ np.arange(8.0)) / g.sum(axis=1))
