"""The reward's terms: the mean relative force error and the contact loss, the dirt layer's
coverage gain, and the penalty of a divergence."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")

from envs_helpers import SHORT, ZERO, rollout  # noqa: E402

from wiping.envs import WipingEnv  # noqa: E402
from wiping.envs.reward import CONTACT_THRESHOLD_N  # noqa: E402
from wiping.errors import WipingError  # noqa: E402


def test_the_reward_is_the_mean_relative_force_error_and_the_contact_loss() -> None:
    e = WipingEnv("tilted_compare", sets=SHORT, decimation=10, contact_loss_penalty=2.0)
    e.reset(seed=0)
    steps = rollout(e, np.array([0.4], dtype=np.float32), steps=30)  # lifted: contact is lost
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
    steps = rollout(e, ZERO)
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
    ((obs, reward, term, trunc, info),) = rollout(e, np.array([-1.0], dtype=np.float32))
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
