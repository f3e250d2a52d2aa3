"""The demonstration the DMP tests learn and fit, and the parameters of tests of RLS itself.

3 DOFs, each with two harmonics, T = 2 s (Ω = π), the x stroke ±0.12 m about x = 0.55 m,
sampled at 500 Hz. Errors are RMS over one period, relative to each DOF's amplitude (largest
deviation from its centre).
"""

from __future__ import annotations

import math

import numpy as np

from wiping.dmp import AdaptiveFrequencyOscillator, DMPParams, DMPState, PeriodicDMP

OMEGA = math.pi
T = 2.0
DT = 0.002
PER = round(T / DT)  # samples per period
CENTRE = np.array([0.55, 0.0, 0.03])


def learning_params(**kwargs: object) -> DMPParams:
    """DMPParams for tests of RLS itself: a P floor (1e-4) below the recursion's own fixed point
    (1 − λ)/r², so it never bites (the package default 0.05 keeps adaptation gains alive)."""
    return DMPParams(**{"p_min": 1e-4, **kwargs})  # type: ignore[arg-type]


# per DOF: (harmonic, amplitude, phase); x is rescaled to a ±0.12 m stroke
SHAPES = {
    "A": [
        [(1, 1.0, 0.0), (2, 0.25, 0.7)],
        [(1, 0.03, math.pi / 2), (2, 0.015, 0.0)],
        [(1, 0.01, 1.0), (2, 0.003, math.pi / 2)],
    ],
    "B": [
        [(1, 0.8, 0.0), (2, 0.45, -0.9)],
        [(1, 0.018, math.pi / 2), (2, -0.018, 0.0)],
        [(1, 0.012, -0.5), (2, 0.004, 0.3)],
    ],
}


def _harmonics(t: np.ndarray, harms: list[tuple[int, float, float]]) -> np.ndarray:
    ph = OMEGA * t
    out = np.zeros((3, t.size))
    for m, a, p in harms:
        w = m * OMEGA
        out[0] += a * np.sin(m * ph + p)
        out[1] += a * w * np.cos(m * ph + p)
        out[2] -= a * w * w * np.sin(m * ph + p)
    return out


def demo(t: np.ndarray, shape: str = "A") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(y, ẏ, ÿ), each (K, 3), of the demonstration at times ``t``."""
    t = np.asarray(t, dtype=float).reshape(-1)
    grid = np.linspace(0.0, T, 20001)
    parts = []
    for j, harms in enumerate(SHAPES[shape]):
        scale = 0.12 / np.abs(_harmonics(grid, harms)[0]).max() if j == 0 else 1.0
        parts.append(scale * _harmonics(t, harms))
    y, yd, ydd = (np.stack([p[i] for p in parts], axis=1) for i in range(3))
    return y + CENTRE, yd, ydd


def amplitude(shape: str = "A") -> np.ndarray:
    y, _, _ = demo(np.arange(PER) * DT, shape)
    return np.abs(y - CENTRE).max(axis=0)


def learn_and_record(
    dmp: PeriodicDMP, t: np.ndarray, y: np.ndarray, yd: np.ndarray, ydd: np.ndarray
) -> np.ndarray:
    """Learn (y, ẏ, ÿ) sampled at ``t`` tick by tick (learn, then step); φ at every tick."""
    phases = np.empty(t.size)
    for k in range(t.size):
        phases[k] = dmp.phase
        dmp.learn_from_reference(y[k], yd[k], ydd[k])
        dmp.step(DT)
    return phases


def learned_state(n_dofs: int = 3, n_kernels: int = 25) -> DMPState:
    """The state of a DMP that learned noise for 300 ticks with an oscillator (DOF 0 adapting)."""
    params = DMPParams(n_kernels=n_kernels, integrator="exact")
    dmp = PeriodicDMP(
        params,
        goal=np.arange(n_dofs) * 0.1,
        omega=3.0,
        phase_source=AdaptiveFrequencyOscillator(3.0),
    )
    rng = np.random.default_rng(0)
    for k in range(300):
        dmp.learn_from_reference(rng.normal(size=n_dofs), rng.normal(size=n_dofs), np.zeros(n_dofs))
        dmp.step(0.002, signal=np.sin(3.1 * k * 0.002))
    dmp.set_mode(0, "adapt")
    return dmp.state()
