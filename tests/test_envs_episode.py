"""The making of an episode: the scenario's overrides (the command line's messages), the agent's
law on the normal DOF, the stages before adaptation and their divergence, and the numpy context
of the steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")

from envs_helpers import SHORT, ZERO, rollout  # noqa: E402

from wiping import cli, load_scenario  # noqa: E402
from wiping.envs import ENV_ID, WipingEnv  # noqa: E402
from wiping.errors import ConfigError, DivergenceError, WipingError  # noqa: E402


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


def test_a_scenario_object_takes_overrides_too() -> None:
    sc = load_scenario("tilted_compare")
    e = WipingEnv(sc, sets="surface.tilt_deg=3")
    assert e.scenario.surface.tilt_deg == 3.0 and e.scenario.task.periods == 60
    assert WipingEnv(sc).scenario is sc


def test_without_a_law_the_normal_dof_repeats() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT)
    e.reset(seed=0)
    dmp = e._parts.dmp  # type: ignore[union-attr]
    w = dmp.weights.copy()
    assert dmp.modes[2] == "repeat"
    rollout(e, np.array([-0.2], dtype=np.float32), steps=50)
    np.testing.assert_array_equal(dmp.weights, w)


def test_a_reset_that_diverges_says_so_and_leaves_no_episode() -> None:
    tight = ["force.safety_limit_n=10", "force.target_n=9.9"]  # settling overshoots 10 N
    e = WipingEnv("tilted_compare", sets=[*SHORT, *tight])
    with pytest.raises(DivergenceError) as exc:
        e.reset(seed=0)
    assert str(exc.value).startswith("the episode diverged during the settle stage: measured ")
    with pytest.raises(WipingError, match=r"^call reset\(\) before step\(\)$"):
        e.step(ZERO)


def test_a_floating_point_error_terminates_and_the_callers_numpy_state_is_kept() -> None:
    before = np.geterr()
    e = WipingEnv("tilted_compare", sets=SHORT, action_mode="error", action_scale=1e308)
    e.reset(seed=0)
    steps = rollout(e, np.ones(1, dtype=np.float32), steps=50)
    _, reward, term, trunc, info = steps[-1]
    assert reward < -1.0  # the divergence penalty
    assert term and not trunc and len(steps) < 50
    assert info["reason"].startswith("floating-point error (overflow encountered in ")
    assert np.geterr() == before  # the ticks raise, the caller's code does not
    assert e._numeric is not None  # numpy >= 2: the context-local state
