"""DMPParams: defaults, derived numbers, validation messages, the Euler stability bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.dmp import AFOParams, DMPParams, euler_step_limit
from wiping.dmp.integrators import euler_matrix


def test_defaults_follow_the_paper() -> None:
    p = DMPParams()
    assert (p.n_kernels, p.alpha_z, p.beta_z, p.width_factor, p.r) == (25, 8.0, 2.0, 2.5, 1.0)
    assert p.width == 62.5
    assert p.stiffness == 16.0
    assert (p.forgetting, p.p_init, p.p_max) == (0.9995, 1.0, 1.0)
    assert p.integrator == "euler"
    assert p.learning_error == "local"
    assert DMPParams(alpha_z=48.0).beta_z == 12.0
    assert DMPParams(p_init=5.0).p_max == 5.0


def test_round_trip_dict() -> None:
    p = DMPParams(n_kernels=30, beta_z=3, integrator="exact")
    q = DMPParams.from_dict(p.to_dict())
    assert q == p
    assert isinstance(q.beta_z, float)
    with pytest.raises(ConfigError, match=r"^DMPParams got unknown keys \['tau'\]$"):
        DMPParams.from_dict({"n_kernels": 10, "tau": 2.0})


def test_phase_source_and_oscillator_round_trip() -> None:
    p = DMPParams(phase_source="afo", afo=AFOParams(coupling=2.0, n_harmonics=4))
    d = p.to_dict()
    assert d["phase_source"] == "afo" and d["afo"]["n_harmonics"] == 4
    assert DMPParams.from_dict(d) == p
    assert DMPParams().phase_source == "constant" and DMPParams().afo == AFOParams()
    with pytest.raises(ConfigError, match=r"^DMPParams got unknown keys \['afo.k'\]$"):
        DMPParams.from_dict({"afo": {"k": 1.0}})


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_kernels": 1}, "n_kernels must be in [2, 500], got 1"),
        ({"n_kernels": 2.5}, "n_kernels must be an integer, got 2.5"),
        ({"forgetting": 1.5}, "forgetting must be in (0, 1], got 1.5"),
        ({"forgetting": 0.0}, "forgetting must be in (0, 1], got 0"),
        ({"forgetting": math.nan}, "forgetting must be finite, got nan"),
        ({"alpha_z": -8.0}, "alpha_z must be in [0.01, 1000], got -8"),
        ({"alpha_z": 1e308}, "alpha_z must be in [0.01, 1000], got 1e+308"),
        ({"beta_z": 0.0}, "beta_z must be in [0.0025, 1000], got 0"),
        ({"width_factor": 0.0}, "width_factor must be in (0, 100], got 0"),
        ({"r": 0.0}, "r must be in [0.001, 1000], got 0"),
        ({"p_init": -1.0}, "p_init must be in (0, 1000], got -1"),
        ({"p_min": 2.0}, "p_min must be in [0, p_init (1)], got 2"),
        ({"p_min": -0.1}, "p_min must be in [0, p_init (1)], got -0.1"),
        ({"p_max": 0.5}, "p_max must be in [p_init (1), 1e+12], got 0.5"),
        ({"integrator": "rk4"}, "integrator must be one of 'euler', 'exact', got 'rk4'"),
        ({"learning_error": "x"}, "learning_error must be one of 'local', 'global', got 'x'"),
        ({"phase_source": "hopf"}, "phase_source must be one of 'constant', 'afo', got 'hopf'"),
        ({"afo": {"coupling": 2.0}}, "afo must be an AFOParams, got dict"),
    ],
)
def test_validation_messages(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = dict(kwargs)
    with pytest.raises(ConfigError) as info:
        DMPParams(**args)  # type: ignore[arg-type]
    assert str(info.value) == message


@pytest.mark.parametrize(("alpha", "beta"), [(8.0, 2.0), (48.0, 12.0), (8.0, 0.5), (8.0, 6.0)])
def test_euler_step_limit_is_the_stability_edge(alpha: float, beta: float) -> None:
    p = DMPParams(alpha_z=alpha, beta_z=beta)
    tau = euler_step_limit(p)
    s = np.zeros((2, 3))
    inside = np.abs(np.linalg.eigvals(euler_matrix(tau * 0.999, alpha, p.stiffness, s)[:, :2]))
    outside = np.abs(np.linalg.eigvals(euler_matrix(tau * 1.001, alpha, p.stiffness, s)[:, :2]))
    assert inside.max() < 1.0
    assert outside.max() > 1.0
