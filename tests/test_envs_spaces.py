"""The environment's action and observation: the three action modes and their scales, the
observation of the state after a step and its bounds, and the one-line errors for bad actions."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")

from envs_helpers import SHORT, ZERO, rollout  # noqa: E402

from wiping.envs import OBSERVATION, WipingEnv  # noqa: E402
from wiping.envs.spaces import ERROR_SCALE, OFFSET_SCALE_M  # noqa: E402
from wiping.errors import ActionError  # noqa: E402


@pytest.fixture(scope="module")
def env() -> Iterator[WipingEnv]:
    """One reset env on a one-period ``tilted_compare`` (tests that step it reset it first)."""
    e = WipingEnv("tilted_compare", sets=SHORT)
    e.reset(seed=0)
    yield e
    e.close()


def test_the_offset_moves_the_target_along_the_normal(env: WipingEnv) -> None:
    env.reset(seed=0)
    obs, *_ = env.step(np.array([0.5], dtype=np.float32))
    dmp = env._parts.dmp  # type: ignore[union-attr]
    target = obs[OBSERVATION["target"]]
    np.testing.assert_allclose(target, dmp.y + [0.0, 0.0, 0.5 * OFFSET_SCALE_M], atol=1e-7)
    assert env.action_scale == OFFSET_SCALE_M


def test_a_constant_coupling_moves_the_dofs_rest_by_d_over_alpha_beta() -> None:
    """The lift along z only; the tempo governor is off, since the lifted run's joints move
    otherwise, which would shift the two runs' phases (and so x, y) against each other."""
    targets = {}
    sets = [*SHORT, "control.speed_governor=false"]
    for a in (0.0, 1.0):
        e = WipingEnv("tilted_compare", sets=sets, action_mode="coupling")
        e.reset(seed=0)
        steps = rollout(e, np.array([a], dtype=np.float32), steps=300)
        targets[a] = steps[-1][0][OBSERVATION["target"]]
    p = e.scenario.dmp
    assert e.action_scale == pytest.approx(p.alpha_z * p.beta * OFFSET_SCALE_M)
    lift = targets[1.0] - targets[0.0]
    assert lift[2] == pytest.approx(OFFSET_SCALE_M, abs=2e-6)  # float32 target
    assert lift[:2] == pytest.approx([0.0, 0.0], abs=1e-6)


def test_an_error_is_what_the_normal_dof_learns_from() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT, action_mode="error")
    assert e.action_scale == ERROR_SCALE
    e.reset(seed=0)
    z0 = e._parts.dmp.y[2]  # type: ignore[union-attr]
    assert e._parts.dmp.modes[2] == "adapt"  # type: ignore[union-attr]
    rollout(e, np.array([0.002], dtype=np.float32), steps=250)  # e = 1: the weights grow
    w = e._parts.dmp.weights[:, 2]  # type: ignore[union-attr]
    assert np.all(w > 0.0)
    assert e._parts.dmp.y[2] > z0 + 0.01  # type: ignore[union-attr]


def test_the_observation_is_the_state_after_the_step(env: WipingEnv) -> None:
    env.reset(seed=0)
    obs, *_ = env.step(ZERO)
    parts = env._parts
    assert parts is not None
    cell, dmp = parts.cell, parts.dmp
    expect = np.concatenate(
        [
            [math.sin(dmp.phase), math.cos(dmp.phase)],
            cell.measured_force_world(),
            [6.0],
            cell.tool_tip_pos(),
            cell.tool_tip_vel(),
            dmp.y,
        ]
    )
    np.testing.assert_array_equal(obs, expect.astype(np.float32))


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.array([np.nan], dtype=np.float32), "action must be finite, got nan"),
        (
            np.array([1.5]),
            "action must be in [-1, 1] (scaled by action_scale = 0.02 in "
            "action_mode 'offset'), got 1.5",
        ),
        (
            np.array([-1.0001]),
            "action must be in [-1, 1] (scaled by action_scale = 0.02 in "
            "action_mode 'offset'), got -1.0001",
        ),
        (np.zeros(2), "action must have shape (1,), got shape (2,)"),
        (0.5, "action must have shape (1,), got shape ()"),
        (np.zeros((1, 1)), "action must have shape (1,), got shape (1, 1)"),
        ("left", "action must be an array of shape (1,), got 'left'"),
    ],
)
def test_bad_actions_get_a_one_line_error(env: WipingEnv, action: object, message: str) -> None:
    with pytest.raises(ActionError) as exc:
        env.step(action)  # type: ignore[arg-type]
    assert str(exc.value) == message


def test_the_observation_bounds_hold_every_force_reference() -> None:
    e = WipingEnv("sinusoidal_force", sets=SHORT)
    space = e.observation_space
    assert space.high[OBSERVATION["force_ref"]][0] == 8.0  # 6 + 2 sin φ
    assert space.high[OBSERVATION["force"]][0] == 200.0  # twice the safety limit
    e.reset(seed=0)
    refs = [s[0][OBSERVATION["force_ref"]][0] for s in rollout(e, ZERO, steps=500)]
    assert max(refs) == pytest.approx(8.0, abs=1e-3) and min(refs) == pytest.approx(4.0, abs=1e-3)
