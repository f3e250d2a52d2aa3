"""Gymnasium environments: the wiping cell, its DMP and laws for learning-based force adaptation.

``import wiping.envs`` registers :data:`ENV_ID`, so that
``gymnasium.make("wiping/Wiping-v0", scenario="tilted_compare", sets=["task.periods=5"])`` builds
a :class:`WipingEnv` (``gymnasium.make("wiping.envs:wiping/Wiping-v0", ...)`` imports this module
itself). Needs the optional extra ``rl`` (Gymnasium ≥ 1.0): ``pip install -e '.[rl]'``.

Modules: :mod:`~wiping.envs.env` (the environment), :mod:`~wiping.envs.spaces` (its action and
observation), :mod:`~wiping.envs.episode` (the making of an episode), :mod:`~wiping.envs.reward`
(the reward's terms), :mod:`~wiping.envs.agent` (the agent's law on the normal DOF),
:mod:`~wiping.envs.policies` (a law as a policy).
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - the tests install the extra
    raise ImportError(
        "wiping.envs needs the optional extra 'rl' (gymnasium>=1.0): pip install -e '.[rl]'"
    ) from exc

from wiping.envs.agent import AgentLaw
from wiping.envs.env import WipingEnv
from wiping.envs.episode import NO_LAW
from wiping.envs.policies import LawPolicy
from wiping.envs.spaces import ACTION_MODES, OBSERVATION

ENV_ID = "wiping/Wiping-v0"
"""The registered id; keyword arguments of ``gymnasium.make`` go to :class:`WipingEnv`."""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="wiping.envs.env:WipingEnv")

__all__ = ["ACTION_MODES", "ENV_ID", "NO_LAW", "OBSERVATION", "AgentLaw", "LawPolicy", "WipingEnv"]
