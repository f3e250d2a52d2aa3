"""The agent's law on the normal DOF: its error and coupling, alone or added to a kept law's, and
the DMP mode it leaves the DOF in."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")

from wiping.adaptation.base import AdaptationLaw, Observation
from wiping.adaptation.diff import Diff, DiffGains
from wiping.adaptation.direct import Direct, DirectGains
from wiping.adaptation.velocity_resolved import VelocityResolved
from wiping.dmp import DMPParams, PeriodicDMP
from wiping.envs import AgentLaw
from wiping.errors import ConfigError


def _obs(force_z: float) -> Observation:
    return Observation(0.0, 0.004, 0.0, math.pi, np.array([0.0, 0.0, force_z]), 6.0, np.zeros(3))


def _dmp() -> PeriodicDMP:
    dmp = PeriodicDMP(DMPParams(), goal=np.array([0.55, 0.0, 0.3]), omega=math.pi)
    dmp.set_mode([0, 1, 2], "repeat")
    dmp.update_from_error(np.zeros(3))  # nothing: every DOF repeats
    return dmp


def test_alone_the_agent_answers_its_actions_and_logs_the_force_error() -> None:
    agent = AgentLaw(2)
    agent.error, agent.coupling = 0.5, -0.25
    st = agent.step(_obs(4.0))
    assert (st.error, st.coupling, st.reference, st.signal) == (0.5, -0.25, None, 2.0)


def test_with_a_kept_law_the_agent_adds_to_its_answer() -> None:
    gains = DirectGains(kl=0.01, kfb=0.5)
    agent = AgentLaw(2, inner=Direct(gains))
    agent.error, agent.coupling = 0.5, -0.25
    st, alone = agent.step(_obs(4.0)), Direct(gains).step(_obs(4.0))
    assert st.error == alone.error + 0.5 and st.coupling == alone.coupling - 0.25
    assert st.signal == alone.signal and st.reference is None
    vr = AgentLaw(2, inner=VelocityResolved())
    vr.start(_dmp())
    assert vr.step(_obs(4.0)).reference is not None  # a learning law's reference passes


@pytest.mark.parametrize(
    ("inner", "learns", "mode"),
    [
        (None, False, "repeat"),
        (None, True, "adapt"),
        (Diff(DiffGains()), False, "adapt"),
        (VelocityResolved(), False, "learn"),
    ],
)
def test_the_normal_dof_is_the_kept_laws_or_the_agents(
    inner: AdaptationLaw | None, learns: bool, mode: str
) -> None:
    dmp = _dmp()
    AgentLaw(2, inner=inner, learns=learns).start(dmp)
    assert dmp.modes == ("repeat", "repeat", mode)


def test_a_kept_law_on_another_dof_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"^inner law acts on DOF 0, the agent on 2$"):
        AgentLaw(2, inner=Diff(dof=0))
