"""The Gymnasium environment: the API checker, registration, the runner's ticks, truncation, seeds,
vector envs, rendering, and the one-line errors for bad arguments (the action modes and the
observation: test_envs_spaces.py; the making of an episode and its overrides:
test_envs_episode.py; the reward and termination: test_envs_reward.py)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")

from envs_helpers import SHORT, ZERO, rollout  # noqa: E402

from wiping import load_scenario  # noqa: E402
from wiping.app.experiment import run_method  # noqa: E402
from wiping.config.load import bundled_scenarios  # noqa: E402
from wiping.envs import ENV_ID, OBSERVATION, WipingEnv  # noqa: E402
from wiping.errors import ConfigError, WipingError  # noqa: E402


@pytest.fixture(scope="module")
def env() -> Iterator[WipingEnv]:
    """One reset env on a one-period ``tilted_compare`` (tests that step it reset it first)."""
    e = WipingEnv("tilted_compare", sets=SHORT)
    e.reset(seed=0)
    yield e
    e.close()


# -- the API ----------------------------------------------------------------------------------


def test_check_env_passes_without_a_warning() -> None:
    from gymnasium.utils.env_checker import check_env

    e = gym.make(ENV_ID, scenario="tilted_compare", sets=SHORT)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(e.unwrapped)
    assert [str(w.message) for w in caught] == []
    e.close()


def test_registered_under_its_id_and_with_the_module_prefix() -> None:
    e = gym.make(ENV_ID, scenario="flat_acquire", sets=["task.periods=2", "surface.kind=flat"])
    assert isinstance(e.unwrapped, WipingEnv)
    assert e.unwrapped.scenario.name == "flat_acquire"
    assert e.unwrapped.scenario.task.periods == 2
    e2 = gym.make("wiping.envs:" + ENV_ID, method="diff", action_mode="coupling", decimation=5)
    assert e2.unwrapped.method == "diff" and e2.unwrapped.decimation == 5
    assert e2.unwrapped.dt == pytest.approx(0.02)
    assert e2.unwrapped.metadata["render_fps"] == pytest.approx(50.0)


@pytest.mark.parametrize("name", sorted(bundled_scenarios()))
def test_every_scenario_resets_and_steps(name: str) -> None:
    e = WipingEnv(name, sets=SHORT)
    obs, info = e.reset(seed=1)
    assert obs in e.observation_space and obs.dtype == np.float32
    for obs, _, term, trunc, _ in rollout(e, ZERO, steps=5):
        assert obs in e.observation_space
        assert not term and not trunc
    assert info["period"] == 1 and info["omega"] > 0.0


def test_async_vector_env_runs_a_few_steps() -> None:
    def make() -> gym.Env:
        return gym.make(ENV_ID, scenario="tilted_compare", sets=SHORT, decimation=2)

    venv = gym.vector.AsyncVectorEnv([make, make])
    try:
        obs, _ = venv.reset(seed=[0, 1])
        assert obs.shape == (2, 15) and obs.dtype == np.float32
        assert not np.array_equal(obs[0, OBSERVATION["force"]], obs[1, OBSERVATION["force"]])
        for _ in range(3):
            obs, reward, term, trunc, _ = venv.step(np.full((2, 1), 0.1, dtype=np.float32))
        assert reward.shape == (2,) and np.all(np.isfinite(reward))
        assert not term.any() and not trunc.any()
    finally:
        venv.close()


# -- the runner's ticks -----------------------------------------------------------------------


@pytest.mark.parametrize("pad", ["sphere", "flat"])
def test_zero_actions_with_a_kept_law_are_the_runners_run_bit_for_bit(pad: str) -> None:
    sets = [*SHORT, f"tool.pad={pad}"]  # the flat pad's series too (patch_forces, normal_face)
    e = WipingEnv("tilted_compare", sets=sets, method="diff", decimation=7)
    e.reset(seed=0)
    steps = rollout(e, ZERO)
    assert steps[-1][3] and not steps[-1][2]  # truncated after the period, not terminated
    assert len(steps) == math.ceil(500 / 7)
    ours = e.episode_series()
    theirs = run_method(load_scenario("tilted_compare", sets), "diff").series
    assert ours.keys() == theirs.keys()
    for key in ours:
        np.testing.assert_array_equal(ours[key], theirs[key], err_msg=key)
    assert (
        steps[-1][4]["metrics"]["force_rms_per_period"]
        == e.episode_metrics()["force_rms_per_period"]
    )


def test_a_seed_is_the_scenarios_seed_and_resets_repeat() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT)
    first, _ = e.reset()  # the scenario's own seed (0) the first time
    assert e.scenario.seed == 0
    seeded, _ = e.reset(seed=0)
    np.testing.assert_array_equal(first, seeded)
    other, _ = e.reset(seed=5)
    assert e.scenario.seed == 5 and not np.array_equal(other, seeded)  # another noise draw
    e.reset(seed=5)
    a = [s[0] for s in rollout(e, np.array([0.3], dtype=np.float32), steps=20)]
    drawn_after_5 = e.reset()[0], e.scenario.seed
    e.reset(seed=5)
    b = [s[0] for s in rollout(e, np.array([0.3], dtype=np.float32), steps=20)]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    again = e.reset()[0], e.scenario.seed
    assert again[1] == drawn_after_5[1] != 5
    np.testing.assert_array_equal(again[0], drawn_after_5[0])


# -- before reset -----------------------------------------------------------------------------


def test_a_step_before_reset_is_refused() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT)
    with pytest.raises(WipingError, match=r"^call reset\(\) before step\(\)$"):
        e.step(ZERO)
    assert e.render() is None  # no render mode


# -- rendering --------------------------------------------------------------------------------


def test_rgb_array_renders_the_cell_offscreen() -> None:
    e = gym.make(ENV_ID, sets=SHORT, render_mode="rgb_array", width=160, height=120)
    e.reset(seed=0)
    frame = e.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5.0  # a scene, not a blank image
    e.step(ZERO)
    assert e.render() is not frame
    e.close()
    e.close()


# -- bad input --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"scenario": "tilted"}, "unknown scenario 'tilted'; available: "),
        (
            {"method": "pid"},
            "method must be one of 'none', 'velocity_resolved', 'direct', 'diff', got 'pid'",
        ),
        (
            {"action_mode": "torque"},
            "action_mode must be one of 'offset', 'coupling', 'error', got 'torque'",
        ),
        (
            {"action_mode": "error", "method": "velocity_resolved"},
            "action_mode 'error' needs a "
            "law that adapts from an error, or none: method 'velocity_resolved' learns a reference",
        ),
        ({"decimation": 0}, "decimation must be in [1, 500], got 0"),
        ({"decimation": 2.0}, "decimation must be an integer, got 2"),
        ({"action_scale": -1.0}, "action_scale must be > 0, got -1"),
        ({"contact_loss_penalty": math.nan}, "contact_loss_penalty must be finite, got nan"),
        ({"render_mode": "human"}, "render_mode must be one of 'rgb_array', got 'human'"),
        ({"scenario": 3}, "scenario must be a name, a TOML path or a Scenario, got 3"),
    ],
)
def test_bad_arguments_get_a_one_line_error(kwargs: dict, message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        WipingEnv(**kwargs)
    assert str(exc.value).startswith(message)


def test_bad_reset_arguments_get_a_one_line_error(env: WipingEnv) -> None:
    with pytest.raises(ConfigError, match=r"^seed must be in \[0, 4294967295\], got -1$"):
        env.reset(seed=-1)
    with pytest.raises(ConfigError, match=r"^reset takes no options, got \['periods'\]$"):
        env.reset(options={"periods": 3})
