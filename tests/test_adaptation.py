"""Adaptation laws: equations and sign conventions, checked on their own numbers."""

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.adaptation.base import Observation
from wiping.adaptation.diff import Diff, DiffGains
from wiping.adaptation.direct import Direct, DirectGains
from wiping.adaptation.filters import StateVariableFilter
from wiping.adaptation.velocity_resolved import VelocityResolved, VelocityResolvedGains
from wiping.dmp import DMPParams, PeriodicDMP
from wiping.dmp.rls import mean_activation, pass_gain

G_NOMINAL = pass_gain(62.5, 500, 0.9995, 0.05, 1.0)
"""G at the default DMP, T = 2 s and 250 Hz (n_T = 500): about r² p_min n_T Γ̄."""


def obs(force_z: float, ref: float = 6.0, dt: float = 0.004, omega: float = math.pi) -> Observation:
    return Observation(
        t=0.0,
        dt=dt,
        phase=0.0,
        omega=omega,
        force=np.array([0.0, 0.0, force_z]),
        force_ref=ref,
        tool_pos=np.zeros(3),
    )


def test_direct_eq14_sign_lowers_the_tool_when_force_is_too_small() -> None:
    law = Direct(DirectGains(kl=0.01, kfb=0.5))
    step = law.step(obs(4.0))
    # e = -kl_tick (F0 - F), kl_tick = kl αz βz / G = 0.01 * 16 / G
    assert step.error == pytest.approx(-0.01 * 16.0 / G_NOMINAL * 2.0)
    assert step.coupling == pytest.approx(-1.0)
    assert step.signal == pytest.approx(2.0)
    assert law.mode == "adapt"


def test_velocity_resolved_integrates_eq11_and_adds_eq13_term() -> None:
    law = VelocityResolved(VelocityResolvedGains(kp=0.01, kd=0.002))
    law.reset(y0=0.2, omega=math.pi, alpha_z=8, beta_z=2)
    y_ref = 0.0
    for _ in range(250):  # 1 s of a constant 2 N shortfall
        ref = law.step(obs(4.0)).reference
        assert ref is not None
        y_ref = ref[0]
    # y0 - (kp * 2 N * 1 s + kd * 2 N)
    assert y_ref == pytest.approx(0.2 - (0.02 + 0.004), rel=1e-9)
    assert law.mode == "learn"


def test_velocity_resolved_rate_converges_to_eq10() -> None:
    law = VelocityResolved(VelocityResolvedGains(kp=0.01))
    law.reset(y0=0.0, omega=math.pi, alpha_z=8, beta_z=2)
    for _ in range(500):
        ref = law.step(obs(5.0)).reference
    assert ref is not None
    assert ref[1] == pytest.approx(-0.01)
    assert ref[2] == pytest.approx(0.0, abs=1e-9)


def test_diff_eq16_steady_state_is_alpha_beta_epsilon() -> None:
    law = Diff(DiffGains(kl=1e-3, filter_hz=8.0))
    law.reset(y0=0.0, omega=math.pi, alpha_z=8.0, beta_z=2.0)
    for _ in range(2000):
        step = law.step(obs(5.0))
    # constant error: eps = -kl/G * 1 N, derivatives vanish, e = alpha*beta*eps
    assert step.error == pytest.approx(8.0 * 2.0 * -1e-3 / G_NOMINAL, rel=1e-6)


def test_diff_uses_derivatives_of_a_ramp() -> None:
    law = Diff(DiffGains(kl=1.0, filter_hz=20.0))
    law.reset(y0=0.0, omega=2.0, alpha_z=8.0, beta_z=2.0)
    dt = 0.001
    for i in range(5000):
        force = 6.0 + 0.5 * i * dt  # eps = -(F0 - F) = 0.5 t
        step = law.step(obs(force, dt=dt, omega=2.0))
    t = 4999 * dt
    lag = 2.0 / (2 * math.pi * 20.0)  # a critically damped 2nd-order filter lags a ramp by 2/w
    expected = (8.0 * 2.0 * 0.5 * (t - lag) + 8.0 / 2.0 * 0.5) / law.pass_gain(
        obs(0.0, 0.0, dt, 2.0)
    )
    assert step.error == pytest.approx(expected, rel=1e-3)


def test_state_variable_filter_tracks_a_sine_with_its_derivatives() -> None:
    f = StateVariableFilter(cutoff_hz=50.0)
    dt, w = 1e-4, 2 * math.pi * 0.5
    f.reset(0.0)
    for i in range(40000):
        f.update(math.sin(w * i * dt), dt)
    t = 39999 * dt
    assert f.value == pytest.approx(math.sin(w * t), abs=0.02)
    assert f.rate == pytest.approx(w * math.cos(w * t), abs=0.05)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: DirectGains(kl=-1.0), r"^kl must be in \[0, 1\], got -1$"),
        (lambda: DiffGains(filter_hz=0.0), r"^filter_hz must be in \(0, 100\], got 0$"),
        (lambda: VelocityResolvedGains(kp=-0.1), r"^kp must be in \[0, 1\], got -0.1$"),
        (lambda: Direct(dof=-1), r"^dof must be >= 0, got -1$"),
        (lambda: StateVariableFilter(cutoff_hz=-2.0), r"^cutoff_hz must be > 0, got -2$"),
    ],
)
def test_bad_gains(make, message) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ConfigError, match=message):
        make()


@pytest.mark.parametrize("cutoff_hz", [8.0, 40.0, 100.0, 1000.0])
def test_state_variable_filter_is_stable_at_any_cutoff(cutoff_hz: float) -> None:
    f = StateVariableFilter(cutoff_hz=cutoff_hz)
    f.reset(0.0)
    for _ in range(2000):  # a step, sampled at the 250 Hz task rate
        f.update(1.0, 0.004)
    assert f.value == pytest.approx(1.0, abs=1e-9)
    assert f.rate == pytest.approx(0.0, abs=1e-6)


def test_state_variable_filter_matches_fine_euler_integration() -> None:
    coarse = StateVariableFilter(cutoff_hz=8.0)
    w = 2 * math.pi * 8.0
    x = v = 0.0
    for i in range(250):
        u = math.sin(2 * math.pi * 0.5 * i * 0.004)
        coarse.update(u, 0.004)
        for _ in range(400):  # reference: Euler at 1e-5 s
            a = w * w * (u - x) - 2 * w * v
            v += 1e-5 * a
            x += 1e-5 * v
    assert coarse.value == pytest.approx(x, abs=1e-4)
    assert coarse.rate == pytest.approx(v, abs=1e-3)


def test_force_is_measured_along_the_given_direction() -> None:
    """The controlled direction is an input: a tilted normal sees the projection of the force."""
    n = np.array([np.sin(0.3), 0.0, np.cos(0.3)])
    o = obs(0.0)
    o.force = 5.0 * n + np.array([0.0, 2.0, 0.0])  # 5 N along n plus a lateral 2 N
    o.direction = n
    assert Direct(DirectGains(kl=0.01)).step(o).signal == pytest.approx(1.0)


def test_start_takes_the_dmp_over_on_its_dof() -> None:
    """At the start of adaptation a law owns its DOF's protocol: mode, fresh P, its own state."""
    dmp = PeriodicDMP(DMPParams(), goal=[0.5, 0.0, 0.3], omega=math.pi)
    dmp.set_mode([0, 1, 2], "repeat")
    for _ in range(500):
        dmp.step(0.004)
    P = np.array(dmp.P)
    P[2] = 0.2
    dmp.set_weights(dmp.weights, P)
    law = VelocityResolved(dof=2)
    law.start(dmp)
    assert dmp.modes == ("repeat", "repeat", "learn")
    np.testing.assert_array_equal(dmp.P[2], dmp.params.p_init)
    ref = law.step(obs(6.0)).reference  # no error: the reference stays at the DMP's output
    assert ref is not None and ref[0] == pytest.approx(dmp.y[2])
    diff = Diff(dof=2)
    diff.start(dmp)
    assert dmp.modes[2] == "adapt"


def test_pass_gain_is_r2_p_floor_ticks_mean_activation() -> None:
    """G = r² p̄ n_T Γ̄ with Γ̄ → I0(h) e^(−h), and p̄ the floor while it is above RLS's own P."""
    gbar = mean_activation(62.5, 500)
    assert gbar == pytest.approx(float(np.i0(62.5)) * math.exp(-62.5), rel=1e-12)
    assert pytest.approx(0.05 * 500 * gbar, rel=0.02) == G_NOMINAL  # + the wind-up of P
    # the floor in P = 0.05 r² scales with 1 / r²: G is the same
    assert pass_gain(62.5, 500, 0.9995, 0.05 / 4, 1.0, r=2.0) == pytest.approx(G_NOMINAL, rel=1e-9)
    # no floor: P settles where forgetting balances excitation, p̄ = (1 − λ)/(r² Γ̄), G = (1 − λ) n_T
    assert pass_gain(62.5, 500, 0.999, 0.0, 1.0) == pytest.approx(0.001 * 500, rel=0.01)
    with pytest.raises(ConfigError, match=r"p_min must be > 0 or dmp\.forgetting < 1"):
        pass_gain(62.5, 500, 1.0, 0.0, 1.0)


def test_pass_gain_matches_the_rls_over_one_period() -> None:
    """A constant external error for one period moves the forcing term by about G e: the
    number agrees with the DMP's own recursion."""
    dmp = PeriodicDMP(DMPParams(), goal=[0.0], omega=math.pi)
    dmp.restart_learning([0], "adapt")
    for _ in range(3 * 500):  # P reaches its periodic steady state
        dmp.update_from_error([0.0])
        dmp.step(0.004)
    w0 = np.array(dmp.weights)
    for _ in range(500):
        dmp.update_from_error([1e-3])
        dmp.step(0.004)
    gain = (np.array(dmp.weights) - w0).mean() / 1e-3
    assert gain == pytest.approx(G_NOMINAL, rel=0.005)


@pytest.mark.parametrize(
    ("period_s", "task_hz", "n_kernels"),
    [(2.0, 250.0, 25), (1.5, 250.0, 25), (3.0, 500.0, 25), (2.0, 250.0, 50)],
)
def test_gains_are_depth_per_newton_per_period(
    period_s: float, task_hz: float, n_kernels: int
) -> None:
    """A 1 N force error held for one period moves the DMP's steady output by kl metres, for
    Direct and Diff alike, whatever the period, the task rate or the kernels (measured over the
    second period of the error, once Diff's filter has settled)."""
    params = DMPParams(n_kernels=n_kernels)
    omega, dt = 2 * math.pi / period_s, 1.0 / task_hz
    ticks = round(period_s * task_hz)
    for law in (Direct(DirectGains(kl=1e-3)), Diff(DiffGains(kl=1e-3))):
        dmp = PeriodicDMP(params, goal=[0.0], omega=omega)
        law.dof = 0
        law.start(dmp)
        for i in range(4 * ticks):  # P to its periodic steady state, then 1 N too much force
            if i == 3 * ticks:
                w0 = np.array(dmp.weights)
            force = 6.0 if i < 2 * ticks else 7.0
            dmp.update_from_error([law.step(obs(force, dt=dt, omega=omega)).error])
            dmp.step(dt)
        rise = float((np.array(dmp.weights) - w0).mean()) / params.stiffness
        assert rise == pytest.approx(1e-3, rel=0.01), (law.name, rise)
