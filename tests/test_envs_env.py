"""The Gymnasium environment: the API checker, registration, the runner's ticks, the three action
modes, observation, reward, truncation and termination, seeds, vector envs, rendering, and the
one-line errors for bad input."""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")

from wiping import cli, load_scenario  # noqa: E402
from wiping.app.experiment import run_method  # noqa: E402
from wiping.config.load import bundled_scenarios  # noqa: E402
from wiping.envs import ENV_ID, OBSERVATION, WipingEnv  # noqa: E402
from wiping.envs.env import CONTACT_THRESHOLD_N, ERROR_SCALE, OFFSET_SCALE_M  # noqa: E402
from wiping.errors import ActionError, ConfigError, DivergenceError, WipingError  # noqa: E402

SHORT = ["task.periods=1"]
ZERO = np.zeros(1, dtype=np.float32)


@pytest.fixture(scope="module")
def env() -> Iterator[WipingEnv]:
    """One reset env on a one-period ``tilted_compare`` (tests that step it reset it first)."""
    e = WipingEnv("tilted_compare", sets=SHORT)
    e.reset(seed=0)
    yield e
    e.close()


def _rollout(e: gym.Env, action: np.ndarray, steps: int | None = None) -> list[tuple]:
    out = []
    while steps is None or len(out) < steps:
        obs, r, term, trunc, info = e.step(action)
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    return out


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
    for obs, _, term, trunc, _ in _rollout(e, ZERO, steps=5):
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


def test_zero_actions_with_a_kept_law_are_the_runners_run_bit_for_bit() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT, method="diff", decimation=7)
    e.reset(seed=0)
    steps = _rollout(e, ZERO)
    assert steps[-1][3] and not steps[-1][2]  # truncated after the period, not terminated
    assert len(steps) == math.ceil(500 / 7)
    ours = e.episode_series()
    theirs = run_method(load_scenario("tilted_compare", SHORT), "diff").series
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
    a = [s[0] for s in _rollout(e, np.array([0.3], dtype=np.float32), steps=20)]
    drawn_after_5 = e.reset()[0], e.scenario.seed
    e.reset(seed=5)
    b = [s[0] for s in _rollout(e, np.array([0.3], dtype=np.float32), steps=20)]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    again = e.reset()[0], e.scenario.seed
    assert again[1] == drawn_after_5[1] != 5
    np.testing.assert_array_equal(again[0], drawn_after_5[0])


# -- actions ----------------------------------------------------------------------------------


def test_the_offset_moves_the_target_along_the_normal(env: WipingEnv) -> None:
    env.reset(seed=0)
    obs, *_ = env.step(np.array([0.5], dtype=np.float32))
    dmp = env._parts.dmp  # type: ignore[union-attr]
    target = obs[OBSERVATION["target"]]
    np.testing.assert_allclose(target, dmp.y + [0.0, 0.0, 0.5 * OFFSET_SCALE_M], atol=1e-7)
    assert env.action_scale == OFFSET_SCALE_M


def test_a_constant_coupling_moves_the_dofs_rest_by_d_over_alpha_beta() -> None:
    targets = {}
    for a in (0.0, 1.0):
        e = WipingEnv("tilted_compare", sets=SHORT, action_mode="coupling")
        e.reset(seed=0)
        steps = _rollout(e, np.array([a], dtype=np.float32), steps=300)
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
    _rollout(e, np.array([0.002], dtype=np.float32), steps=250)  # e = 1: the weights grow
    w = e._parts.dmp.weights[:, 2]  # type: ignore[union-attr]
    assert np.all(w > 0.0)
    assert e._parts.dmp.y[2] > z0 + 0.01  # type: ignore[union-attr]


def test_without_a_law_the_normal_dof_repeats() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT)
    e.reset(seed=0)
    dmp = e._parts.dmp  # type: ignore[union-attr]
    w = dmp.weights.copy()
    assert dmp.modes[2] == "repeat"
    _rollout(e, np.array([-0.2], dtype=np.float32), steps=50)
    np.testing.assert_array_equal(dmp.weights, w)


# -- observation, reward, episode end ---------------------------------------------------------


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


def test_the_reward_is_the_mean_relative_force_error_and_the_contact_loss() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT, decimation=10, contact_loss_penalty=2.0)
    e.reset(seed=0)
    steps = _rollout(e, np.array([0.4], dtype=np.float32), steps=30)  # lifted: contact is lost
    s = e.episode_series()
    f, f0 = s["force_true"][:, 2], s["force_ref"]
    lost = f <= CONTACT_THRESHOLD_N
    per_tick = -(((f - f0) / f0) ** 2) - 2.0 * lost
    expect = per_tick.reshape(30, 10).mean(axis=1)
    np.testing.assert_allclose([st[1] for st in steps], expect, rtol=1e-12)
    assert lost.any() and not lost.all()
    terms = steps[-1][4]["reward_terms"]
    assert terms["coverage"] == 0.0
    assert terms["force"] + terms["contact"] == pytest.approx(steps[-1][1])


def test_with_a_dirt_layer_the_reward_adds_the_coverage_gain() -> None:
    """The coverage terms sum to the clean share the episode wiped, as the run's layer finds it."""
    from wiping.analysis.coverage import coverage_metrics
    from wiping.runner.dirt import dirt_map, replay
    from wiping.scene.dirt import contact_data

    sets = ["task.pattern=ellipse", "task.periods=2", "task.start=contact", "task.demo=batch"]
    sets.append("coverage.cell_m=0.005")
    e = WipingEnv("flat_acquire", sets=sets, method="diff", decimation=50, coverage_weight=2.0)
    e.reset(seed=0)
    steps = _rollout(e, ZERO)
    gains = [st[4]["reward_terms"]["coverage"] for st in steps]
    assert min(gains) >= 0.0 and max(gains) > 0.0
    for st in steps:
        t = st[4]["reward_terms"]
        assert t["force"] + t["contact"] + t["coverage"] == pytest.approx(st[1])
    s = e.episode_series()
    contact, fn = contact_data(e.scenario.surface, s["pad_center"], s["force_true"])
    assert e._parts is not None
    layer = dirt_map(e.scenario, e._parts.demo)
    arrays = replay(layer, s["t"], s["period"], contact, fn).arrays
    final = coverage_metrics(arrays, s["t"])["coverage_final"]
    assert sum(gains) == pytest.approx(2.0 * final, abs=1e-12)
    e.close()


def test_a_divergence_terminates_with_the_runners_reason_and_a_penalty() -> None:
    e = WipingEnv("tilted_compare", sets=[*SHORT, "force.safety_limit_n=20"], decimation=5)
    e.reset(seed=0)
    obs0 = e._last_obs.copy()
    ((obs, reward, term, trunc, info),) = _rollout(e, np.array([-1.0], dtype=np.float32))
    assert term and not trunc
    assert info["reason"].startswith("measured contact force ")
    assert info["reason"].endswith(" exceeds the safety limit of 20 N at t = 0.000 s")
    assert reward == -(1.0 + 1.0) * 100  # losing contact for the 100 steps of the period
    np.testing.assert_array_equal(obs, obs0)  # the last good observation
    assert "metrics" in info
    with pytest.raises(
        WipingError, match=r"^the episode has ended: call reset\(\) before step\(\)$"
    ):
        e.step(ZERO)
    e2 = WipingEnv("tilted_compare", sets=[*SHORT, "force.safety_limit_n=20"], divergence_penalty=3)
    e2.reset(seed=0)
    assert e2.step(np.array([-1.0], dtype=np.float32))[1] == -3.0


def test_a_floating_point_error_terminates_and_the_callers_numpy_state_is_kept() -> None:
    before = np.geterr()
    e = WipingEnv("tilted_compare", sets=SHORT, action_mode="error", action_scale=1e308)
    e.reset(seed=0)
    steps = _rollout(e, np.ones(1, dtype=np.float32), steps=50)
    _, reward, term, trunc, info = steps[-1]
    assert reward < -1.0  # the divergence penalty
    assert term and not trunc and len(steps) < 50
    assert info["reason"].startswith("floating-point error (overflow encountered in ")
    assert np.geterr() == before  # the ticks raise, the caller's code does not
    assert e._numeric is not None  # numpy >= 2: the context-local state


def test_a_reset_that_diverges_says_so_and_leaves_no_episode() -> None:
    tight = ["force.safety_limit_n=10", "force.target_n=9.9"]  # settling overshoots 10 N
    e = WipingEnv("tilted_compare", sets=[*SHORT, *tight])
    with pytest.raises(DivergenceError) as exc:
        e.reset(seed=0)
    assert str(exc.value).startswith("the episode diverged during the settle stage: measured ")
    with pytest.raises(WipingError, match=r"^call reset\(\) before step\(\)$"):
        e.step(ZERO)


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


@pytest.mark.parametrize(
    "sets",
    [
        ["surface.tilt_dg=3"],
        ["surface.tilt_deg=50"],
        ["task.periods=abc"],
        ["force"],
        ["robot=ur5"],
    ],
)
def test_bad_overrides_get_the_command_lines_message(
    sets: list[str], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    with pytest.raises(ConfigError) as exc:
        gym.make(ENV_ID, scenario="tilted_compare", sets=sets)
    assert "\n" not in str(exc.value)
    argv = ["run", "tilted_compare", "--no-figures", "--quiet", "--out", str(tmp_path / "o")]
    for s in sets:
        argv += ["--set", s]
    assert cli.main(argv) == 2
    assert capsys.readouterr().err == f"wiping: error: {exc.value}\n"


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


def test_a_scenario_object_takes_overrides_too() -> None:
    sc = load_scenario("tilted_compare")
    e = WipingEnv(sc, sets="surface.tilt_deg=3")
    assert e.scenario.surface.tilt_deg == 3.0 and e.scenario.task.periods == 60
    assert WipingEnv(sc).scenario is sc


def test_the_observation_bounds_hold_every_force_reference() -> None:
    e = WipingEnv("sinusoidal_force", sets=SHORT)
    space = e.observation_space
    assert space.high[OBSERVATION["force_ref"]][0] == 8.0  # 6 + 2 sin φ
    assert space.high[OBSERVATION["force"]][0] == 200.0  # twice the safety limit
    e.reset(seed=0)
    refs = [s[0][OBSERVATION["force_ref"]][0] for s in _rollout(e, ZERO, steps=500)]
    assert max(refs) == pytest.approx(8.0, abs=1e-3) and min(refs) == pytest.approx(4.0, abs=1e-3)
