"""Policies that come with the environment: one of the paper's laws, acting through the action.

:class:`LawPolicy` runs an :class:`~wiping.adaptation.base.AdaptationLaw` in ``"adapt"`` mode
(Direct, Diff, or a new one) as a policy of :class:`~wiping.envs.WipingEnv` with
``method="none"``: from each observation (and the step's ``info``: the clock, Ω and the force
direction, which the observation vector does not carry) it builds the
:class:`~wiping.adaptation.base.Observation` the runner would hand the law, and returns the law's
error (``action_mode="error"``) or coupling (``"coupling"``) divided by the env's
``action_scale``. The environment feeds that error to the DMP's normal DOF as the runner feeds the
law's, so with ``decimation = 1`` the policy drives the episode the law would drive in a run,
up to the float32 rounding of the observation and the action.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from wiping.adaptation.base import AdaptationLaw, Observation
from wiping.envs.env import WipingEnv
from wiping.envs.episode import NO_LAW
from wiping.envs.spaces import OBSERVATION
from wiping.errors import ConfigError

_TWO_PI = 2.0 * math.pi
_FORCE, _TOOL, _TARGET = OBSERVATION["force"], OBSERVATION["tool_pos"], OBSERVATION["target"]


class LawPolicy:
    """``law`` as a policy of ``env`` (module docstring); call :meth:`reset` after each
    ``env.reset``, then ``action = policy(obs, info)`` each step.

    Args:
        law: the law; it must act on the agent's DOF (the DMP's normal DOF).
        env: a :class:`~wiping.envs.WipingEnv` (or a wrapper of one) with ``method="none"`` and
            ``action_mode`` ``"error"`` or ``"coupling"``.
    """

    def __init__(self, law: AdaptationLaw, env: gym.Env[Any, Any]) -> None:
        base = env.unwrapped
        if not isinstance(base, WipingEnv):
            raise ConfigError(f"env must be a WipingEnv, got {type(base).__name__}")
        if base.action_mode not in ("error", "coupling"):
            raise ConfigError(
                f"a law acts through action_mode 'error' or 'coupling', got {base.action_mode!r}"
            )
        if base.method != NO_LAW:
            raise ConfigError(
                f"a law as a policy replaces the env's law: make the env with method='none', "
                f"got {base.method!r}"
            )
        self.law = law
        self.env = base
        self._direction = np.array([0.0, 0.0, 1.0])

    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Reset the law's state as :meth:`AdaptationLaw.start` does (the DMP's part of it, the
        fresh covariance, is the environment's)."""
        p = self.env.scenario.dmp
        y0 = float(obs[_TARGET][self.law.dof]) if self.law.dof < 3 else 0.0
        self.law.reset(y0, float(info["omega"]), p.alpha_z, p.beta)

    def observation(self, obs: np.ndarray, info: dict[str, Any]) -> Observation:
        """The law's :class:`Observation` from the environment's observation and info."""
        phase = math.atan2(float(obs[0]), float(obs[1])) % _TWO_PI
        return Observation(
            t=float(info["t"]),
            dt=self.env.dt,
            phase=phase,
            omega=float(info["omega"]),
            force=obs[_FORCE].astype(np.float64),
            force_ref=float(obs[5]),
            tool_pos=obs[_TOOL].astype(np.float64),
            direction=np.asarray(info.get("direction", self._direction), dtype=np.float64),
        )

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        st = self.law.step(self.observation(obs, info))
        value = st.error if self.env.action_mode == "error" else st.coupling
        return np.array([value / self.env.action_scale], dtype=np.float32)
