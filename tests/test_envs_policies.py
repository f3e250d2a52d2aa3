"""A law as a policy: the Diff law, acting through the environment's ``"error"`` action, drives the
episode the runner's Diff run is (its RMS in period 20 within 5 %, in fact within 1e-5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")

from wiping import load_scenario  # noqa: E402
from wiping.adaptation.diff import Diff  # noqa: E402
from wiping.adaptation.direct import Direct, DirectGains  # noqa: E402
from wiping.app.experiment import run_method  # noqa: E402
from wiping.envs import ENV_ID, LawPolicy, WipingEnv  # noqa: E402
from wiping.errors import ConfigError  # noqa: E402

PERIODS = 20


def _episode(env: gym.Env, policy: LawPolicy) -> dict:
    obs, info = env.reset(seed=0)
    policy.reset(obs, info)
    while True:
        obs, _, term, trunc, info = env.step(policy(obs, info))
        if term or trunc:
            return info


@pytest.mark.slow
def test_the_diff_law_as_a_policy_reproduces_the_runners_rms20() -> None:
    sets = [f"task.periods={PERIODS}"]
    env = gym.make(ENV_ID, scenario="tilted_compare", sets=sets, action_mode="error")
    info = _episode(env, LawPolicy(Diff(env.unwrapped.scenario.gains.diff), env))
    assert "reason" not in info
    ours = info["metrics"]["force_rms_per_period"]
    runner = run_method(load_scenario("tilted_compare", sets), "diff")
    assert runner.status == "ok"
    theirs = runner.metrics["force_rms_per_period"]
    assert len(ours) == len(theirs) == PERIODS
    assert ours[PERIODS - 1] == pytest.approx(theirs[PERIODS - 1], rel=0.05)
    # measured: float32 observations and actions move it by about 1e-7 relative
    assert ours[PERIODS - 1] == pytest.approx(theirs[PERIODS - 1], rel=1e-5)


@pytest.mark.parametrize(("pad", "rtol"), [("sphere", 1e-6), ("flat", 1e-4)])
def test_the_direct_law_as_a_policy_is_the_runners_direct_without_feedback(
    pad: str, rtol: float
) -> None:
    """The same RMS per period but for the float32 of the observations and actions: measured
    5e-8 relative with the sphere, 2.0e-5 with the flat face, whose seven contacts carry the
    rounding further (the default pad)."""
    sets = ["task.periods=2", f"tool.pad={pad}"]
    env = WipingEnv("tilted_compare", sets=sets, action_mode="error")
    info = _episode(env, LawPolicy(Direct(env.scenario.gains.direct), env))
    theirs = run_method(load_scenario("tilted_compare", sets), "direct").metrics
    np.testing.assert_allclose(
        info["metrics"]["force_rms_per_period"], theirs["force_rms_per_period"], rtol=rtol
    )


def test_the_policy_sees_what_the_law_sees_in_the_loop() -> None:
    env = WipingEnv("sinusoidal_force", sets=["task.periods=1"], action_mode="coupling")
    law = Direct(DirectGains(kl=0.0, kfb=0.001))
    policy = LawPolicy(law, env)
    obs, info = env.reset(seed=0)
    policy.reset(obs, info)
    for _ in range(3):
        seen = policy.observation(obs, info)
        action = policy(obs, info)
        obs, _, _, _, info = env.step(action)
        loop = env._loop
        assert loop is not None
        ref = loop.obs  # what the tick's laws were handed
        assert seen.t == ref.t and seen.dt == ref.dt and seen.omega == ref.omega
        assert abs(math.remainder(seen.phase - ref.phase, 2.0 * math.pi)) < 1e-6
        np.testing.assert_allclose(seen.force, ref.force, rtol=1e-6)
        np.testing.assert_allclose(seen.tool_pos, ref.tool_pos, rtol=1e-6)
        assert seen.force_ref == pytest.approx(ref.force_ref, rel=1e-6)
        np.testing.assert_array_equal(seen.direction, ref.direction)
        assert action[0] * env.action_scale == pytest.approx(
            -0.001 * (ref.force_ref - ref.normal_force()), rel=1e-5
        )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, "a law acts through action_mode 'error' or 'coupling', got 'offset'"),
        (
            {"action_mode": "error", "method": "diff"},
            "a law as a policy replaces the env's law: make the env with method='none', got 'diff'",
        ),
    ],
)
def test_a_policy_needs_a_law_free_error_or_coupling_env(kwargs: dict, message: str) -> None:
    env = WipingEnv("tilted_compare", **kwargs)
    with pytest.raises(ConfigError) as exc:
        LawPolicy(Diff(), env)
    assert str(exc.value) == message
    with pytest.raises(ConfigError, match=r"^env must be a WipingEnv, got CartPoleEnv$"):
        LawPolicy(Diff(), gym.make("CartPole-v1"))
