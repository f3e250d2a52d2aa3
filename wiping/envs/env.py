"""A Gymnasium environment over the runner: the agent corrects the wiping DMP on the normal DOF.

An episode is one run of a scenario, built from the runner's public pieces:
:func:`~wiping.runner.assemble` gives the cell, DMP, laws and tutor; ``reset`` runs the settle
stage and the warm-up (or the online demonstration) and starts adaptation
(:func:`~wiping.runner.stages.start_adaptation`); every ``step`` then runs ``decimation`` task
ticks of :class:`~wiping.runner.ClosedLoop` (:func:`~wiping.runner.stages.tick`), the same ticks
:func:`~wiping.runner.run_method` runs, recorded into the same series. The episode is
``truncated`` once the DMP's phase leaves the scenario's last period (``task.periods``; the last
step may then run fewer ticks) and ``terminated`` when the run diverges (the runner's checks:
the force limit, a NaN, a MuJoCo warning, a stalled phase, a floating-point error) or the
joint-speed monitor stops it (``control.joint_speed_stop``; the step's ``info["reason"]`` says
which).

**Which law acts.** ``method="none"`` (the default) switches the scenario's force law off: the
agent replaces it on the DOF along the surface normal. A law's name (``"diff"``, ...) keeps that
law, and the agent's action adds to it (zero actions reproduce the runner's run of that law).
Coaching laws act as in the scenario either way.

**Actions** are one number in [−1, 1], scaled by ``action_scale`` (by default
:data:`DEFAULT_SCALE`) and repeated over the step's ticks:

* ``"offset"``: a displacement of the target along the force direction
  (:attr:`Observation.direction <wiping.adaptation.base.Observation.direction>`, out of the
  surface), m: positive lifts the tool; its change over a tick, over dt, is added to the target
  velocity, so that a smoothly varying offset is tracked without the damping resisting it (a
  jump is a velocity spike for one tick). The DMP is left alone (without a law its normal DOF
  repeats the demonstration's); ``action_scale`` defaults to 2 cm.
* ``"coupling"``: the DMP's coupling term d on the normal DOF, inside eq. (1) (the slot of
  Direct's feedback term, eq. (15)), in forcing units: a constant d moves the DOF's rest by
  d / (αz βz), so the default scale, αz βz · 2 cm, moves it by at most 2 cm.
* ``"error"``: the external error e from which the normal DOF learns, eqs. (7)–(8): the agent is
  an adaptation law in the paper's sense (each of Direct and Diff answers with such an e;
  :class:`~wiping.envs.policies.LawPolicy` runs one as a policy). Default scale 500 (the Diff
  law's largest e, in its first ticks, is 149 on the bundled scenarios). Not with
  ``method="velocity_resolved"``, which learns a reference instead.

**Observation** (float32, :data:`OBSERVATION` names the slices): the DMP's phase as (sin φ,
cos φ), the measured (sensor) force on the tool (3, N, world), the force reference F0(φ) (N), the
tool-tip position (3, m) and velocity (3, m/s), and the target the cell was last given (3, m:
the DMP's, plus the offset). It is the state the next tick's laws see, so a law fed with it acts
as it would in a run. Values are clipped to the space's bounds (:func:`observation_space`).

**Reward** per step, the mean over its ticks of −((F − F0)/F0)² minus ``contact_loss_penalty``
for each tick without contact (F below :data:`CONTACT_THRESHOLD_N`), F the simulator's contact
force along the force direction (the force the runner's RMS measures), plus
:meth:`WipingEnv.coverage_gain` (with a ``coverage`` section the weighted growth of the clean
share of the dirt layer, else 0). A diverging step is
rewarded −``divergence_penalty``, by default the reward of losing contact for the rest of the
nominal episode, so that diverging never pays.

**Seeds.** ``reset(seed=s)`` runs the episode with the scenario's ``seed = s`` (the sensor noise,
the demonstration's variability): the same episode as ``run_method`` with ``--set seed=s``.
``reset()`` runs the scenario's own seed the first time, afterwards a seed drawn from
:attr:`np_random` (seeded by the last given seed), so a sequence of resets is reproducible.

The pieces: :mod:`~wiping.envs.spaces` (the action and the observation),
:mod:`~wiping.envs.episode` (the making of an episode), :mod:`~wiping.envs.reward` (the reward's
terms); this module steps them as the Gymnasium API asks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from wiping.analysis.metrics import run_metrics
from wiping.config.scenario import METHODS, Scenario
from wiping.envs.agent import AgentLaw
from wiping.envs.episode import NO_LAW, build_episode, episode_scenario, numpy_raising_context
from wiping.envs.reward import (
    CONTACT_THRESHOLD_N,
    DirtWiping,
    dirt_wiping,
    divergence_cost,
    tick_reward,
)
from wiping.envs.spaces import (
    ACTION_MODES,
    ERROR_SCALE,
    OBS_SIZE,
    OBSERVATION,
    OFFSET_SCALE_M,
    POSITION_LIMIT_M,
    VELOCITY_LIMIT_M_S,
    action_space,
    apply_action,
    check_action,
    default_scale,
    observation_space,
    observe,
)
from wiping.errors import ConfigError, DivergenceError, WipingError
from wiping.runner import NUMERIC_ERRORS, ClosedLoop, Parts, coached, numeric_errors_raised
from wiping.runner.run import loop_series
from wiping.runner.stages import adaptation_done, tick
from wiping.util.validation import check_choice, check_int, check_nonnegative, check_positive

_SEED_MAX = 2**32 - 1


class WipingEnv(gym.Env[np.ndarray, np.ndarray]):
    """The wiping cell as a Gymnasium environment (module docstring).

    Args:
        scenario: a bundled scenario name, a TOML path or a
            :class:`~wiping.config.scenario.Scenario`.
        sets: ``--set``-style ``KEY=VALUE`` overrides (a list or one text).
        method: ``"none"`` (or ``None``): the agent replaces the force law; a law's name keeps
            it and the agent adds to it.
        action_mode: ``"offset"``, ``"coupling"`` or ``"error"``.
        decimation: task ticks per step (the action is repeated), at most one nominal period.
        action_scale: the action's value at ±1, in the mode's units; ``None``: the default.
        contact_loss_penalty: subtracted from a tick's reward without contact, ≥ 0.
        coverage_weight: the weight of :meth:`coverage_gain` (a scenario with a ``coverage``
            section), ≥ 0.
        divergence_penalty: the reward of a diverging step is minus this; ``None``: the
            reward of losing contact for the rest of the episode.
        render_mode: ``None`` or ``"rgb_array"`` (offscreen, ``MUJOCO_GL=egl`` headless).
        width: rendered frame width, pixels.
        height: rendered frame height, pixels.
        camera: a camera of the model (name or id) or ``None`` (the video's default camera).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 250.0}  # noqa: RUF012

    def __init__(
        self,
        scenario: str | Path | Scenario = "tilted_compare",
        *,
        sets: Sequence[str] | str | None = (),
        method: str | None = NO_LAW,
        action_mode: str = "offset",
        decimation: int = 1,
        action_scale: float | None = None,
        contact_loss_penalty: float = 1.0,
        coverage_weight: float = 1.0,
        divergence_penalty: float | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
        camera: str | int | None = None,
    ) -> None:
        self._base = episode_scenario(scenario, sets)
        self.method = check_choice(
            "method", NO_LAW if method is None else method, (NO_LAW, *METHODS)
        )
        self.action_mode = check_choice("action_mode", action_mode, ACTION_MODES)
        if action_mode == "error" and self.method == "velocity_resolved":
            raise ConfigError(
                "action_mode 'error' needs a law that adapts from an error, or none: "
                "method 'velocity_resolved' learns a reference"
            )
        task, control = self._base.task, self._base.control
        self.ticks_per_period = round(task.period_s * control.task_hz)
        self.decimation = check_int("decimation", decimation, 1, self.ticks_per_period)
        self.action_scale = (
            default_scale(self._base, action_mode)
            if action_scale is None
            else check_positive("action_scale", action_scale)
        )
        self.contact_loss_penalty = check_nonnegative("contact_loss_penalty", contact_loss_penalty)
        self.coverage_weight = check_nonnegative("coverage_weight", coverage_weight)
        self.divergence_penalty = (
            None
            if divergence_penalty is None
            else check_nonnegative("divergence_penalty", divergence_penalty)
        )
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.width = check_int("width", width, 16, 8192)
        self.height = check_int("height", height, 16, 8192)
        self.camera = camera
        self.dt = self.decimation / control.task_hz
        """Simulated time per step, s."""
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.dt}
        self.action_space = action_space()
        self.observation_space = observation_space(self._base)
        self._obs_low = self.observation_space.low
        self._obs_high = self.observation_space.high
        self.scenario = self._base
        """The current episode's scenario (its ``seed`` the episode's)."""
        self._parts: Parts | None = None
        self._loop: ClosedLoop | None = None
        self._agent: AgentLaw | None = None
        self._done = False
        self._seeded = False
        self._steps_left = 0
        self._last_obs = np.zeros(OBS_SIZE, dtype=np.float32)
        self._numeric = numpy_raising_context()
        self._ticked: tuple[int, float, float] = (0, 0.0, 0.0)
        """The ticks of the current step so far, their force terms' sum and their contact losses."""
        self._renderer: Any = None
        self._render_model: Any = None
        self._dirt: DirtWiping | None = None
        """The episode's dirt layer (a scenario with a ``coverage`` section), else ``None``."""
        self._render_camera: Any = None

    # -- episode -------------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Build the episode's parts, run the settle stage and the warm-up or demonstration, and
        start adaptation; the observation is the state the first adaptation tick sees.

        Raises:
            ConfigError: a bad seed, or any ``options`` (none are used).
            DivergenceError: the run diverged before adaptation began.
        """
        if options:
            raise ConfigError(f"reset takes no options, got {sorted(options)}")
        if seed is not None:
            episode_seed = check_int("seed", seed, 0, _SEED_MAX)
            super().reset(seed=episode_seed)
        elif not self._seeded:
            episode_seed = self._base.seed
            super().reset(seed=episode_seed)
        else:
            episode_seed = int(self.np_random.integers(0, _SEED_MAX, endpoint=True))
        self._seeded = True
        self._parts = self._loop = self._agent = None  # until the new episode is built
        self.scenario = (
            self._base
            if episode_seed == self._base.seed
            else dataclasses.replace(self._base, seed=episode_seed)
        )
        self._build()
        self._done = False
        self._steps_left = math.ceil(
            self.scenario.task.periods * self.ticks_per_period / self.decimation
        )
        self._last_obs = self._observe()
        return self._last_obs.copy(), self._info()

    def _build(self) -> None:
        """Assemble the episode's parts and run the stages before adaptation
        (:func:`~wiping.envs.episode.build_episode`); a new dirt layer."""
        sc = self.scenario
        parts, loop, agent = build_episode(
            sc, self.method, self.action_mode, visual=self.render_mode is not None
        )
        self._parts, self._loop, self._agent = parts, loop, agent
        self._dirt = dirt_wiping(sc, parts)
        self.coverage_gain()  # the demonstration's ticks wipe too, before any reward

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply ``action`` for ``decimation`` ticks (fewer at the end of the last period).

        Raises:
            ActionError: ``action`` is not an array of shape (1,) of finite numbers in [−1, 1].
            WipingError: called before :meth:`reset` or after the episode ended.
        """
        loop, agent = self._loop, self._agent
        if loop is None or agent is None:
            raise WipingError("call reset() before step()")
        if self._done:
            raise WipingError("the episode has ended: call reset() before step()")
        a = check_action(action, self.action_scale, self.action_mode)
        apply_action(a, self.action_scale, self.action_mode, loop, agent)
        steps_left = self._steps_left
        self._steps_left -= 1
        n, force_sum, lost, reason = self._run_ticks(loop)
        terms = {
            "force": force_sum / max(n, 1),
            "contact": -self.contact_loss_penalty * lost / max(n, 1),
            "coverage": self.coverage_gain(),
        }
        terminated = reason is not None
        if terminated:
            reward = -divergence_cost(
                self.divergence_penalty, self.contact_loss_penalty, steps_left
            )
            truncated = False
        else:
            reward = terms["force"] + terms["contact"] + terms["coverage"]
            self._last_obs = self._observe()
            truncated = adaptation_done(loop)
        self._done = terminated or truncated
        info = self._info()
        info["reward_terms"] = terms
        if reason is not None:
            info["reason"] = reason
        if self._done:
            info["metrics"] = self.episode_metrics()
        return self._last_obs.copy(), reward, terminated, truncated, info

    def _run_ticks(self, loop: ClosedLoop) -> tuple[int, float, float, str | None]:
        """Up to ``decimation`` ticks, as :func:`~wiping.runner.stages.adapt` runs them; returns
        the ticks run, the sum of their force terms, their ticks without contact, and the reason
        of a divergence (``None`` without one). Numeric errors are raised as in a run
        (:func:`~wiping.envs.episode.numpy_raising_context`)."""
        try:
            if self._numeric is None:
                with numeric_errors_raised():
                    return self._ticks(loop)
            return self._numeric.run(self._ticks, loop)
        except DivergenceError as exc:
            return self._ticked + (f"{exc.reason} at t = {loop.t:.3f} s",)
        except NUMERIC_ERRORS as exc:
            return self._ticked + (f"floating-point error ({exc}) at t = {loop.t:.3f} s",)

    def _ticks(self, loop: ClosedLoop) -> tuple[int, float, float, None]:
        """The ticks of :meth:`_run_ticks`, keeping the sums so far in ``_ticked``."""
        n, force_sum, lost = 0, 0.0, 0.0
        self._ticked = (n, force_sum, lost)
        # a step starts inside adaptation (the last one would have truncated otherwise)
        while n == 0 or (n < self.decimation and not adaptation_done(loop)):
            tick(loop)
            f, lost_now = tick_reward(loop)
            n, force_sum, lost = n + 1, force_sum + f, lost + lost_now
            self._ticked = (n, force_sum, lost)
        return n, force_sum, lost, None

    def coverage_gain(self) -> float:
        """The reward's coverage term for the step just taken.

        With a ``coverage`` section (area wiping, :mod:`wiping.scene.dirt`): ``coverage_weight``
        times the growth of the target region's clean share (dirt below 0.1) over the ticks since
        the last call, the episode's dirt layer wiped with their true contact (the pad's foot
        point and the normal force, as a run's layer after it); over an episode the terms sum to
        ``coverage_weight`` times the clean share the agent's steps added. Without one, 0.
        """
        dirt, loop = self._dirt, self._loop
        if dirt is None or loop is None:
            return 0.0
        return self.coverage_weight * dirt.wipe(loop.series)

    # -- what the agent sees -------------------------------------------------------------------

    def _observe(self) -> np.ndarray:
        """The observation of the current state (:func:`~wiping.envs.spaces.observe`)."""
        parts, loop = self._parts, self._loop
        assert parts is not None and loop is not None
        return observe(self.scenario, parts, loop, self._obs_low, self._obs_high)

    def _info(self) -> dict[str, Any]:
        """The episode's clock, the DMP's period and Ω, and the force direction: what a law needs
        beyond the observation (:class:`~wiping.envs.policies.LawPolicy`)."""
        parts, loop = self._parts, self._loop
        assert parts is not None and loop is not None
        return {
            "t": loop.t,
            "period": loop.period(),
            "omega": parts.dmp.omega,
            "direction": loop.obs.direction.copy(),
        }

    @property
    def loop(self) -> ClosedLoop | None:
        """The current episode's closed loop (``None`` before :meth:`reset` and while it builds
        the episode), for a caller that runs or times the runner's own ticks on the episode
        (:mod:`wiping.benchmarks.env`). Read-only."""
        return self._loop

    def episode_series(self) -> dict[str, np.ndarray]:
        """The episode's recorded series so far, as a run's (:mod:`wiping.runner.result`)."""
        if self._loop is None:
            raise WipingError("call reset() before episode_series()")
        return loop_series(self._loop.parts, self._loop)

    def episode_metrics(self) -> dict[str, Any]:
        """The run metrics of the episode so far (:func:`wiping.analysis.metrics.run_metrics`), the
        same
        figures as a run's ``metrics.json`` (``force_rms_per_period``, ...)."""
        if self._parts is None:
            raise WipingError("call reset() before episode_metrics()")
        return run_metrics(self.scenario, self.episode_series(), coached(self._parts))

    # -- rendering -----------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"`` the current frame, (height, width, 3) uint8; else
        ``None``."""
        if self.render_mode is None:
            return None
        if self._parts is None:
            raise WipingError("call reset() before render()")
        from wiping.viz.video import offscreen_renderer, resolve_camera

        model, data = self._parts.cell.model, self._parts.cell.data
        if self._render_model is not model:
            self.close()
            self._render_camera = resolve_camera(model, self.camera)
            self._renderer = offscreen_renderer(model, self.width, self.height)
            self._render_model = model
        self._renderer.update_scene(data, camera=self._render_camera)
        return np.asarray(self._renderer.render())

    def close(self) -> None:
        """Release the renderer (the episode's state stays); may be called more than once."""
        if self._renderer is not None:
            self._renderer.close()
        self._renderer = self._render_model = None


__all__ = [  # the names moved to spaces, episode and reward are still found here
    "ACTION_MODES",
    "CONTACT_THRESHOLD_N",
    "ERROR_SCALE",
    "NO_LAW",
    "OBSERVATION",
    "OBS_SIZE",
    "OFFSET_SCALE_M",
    "POSITION_LIMIT_M",
    "VELOCITY_LIMIT_M_S",
    "WipingEnv",
    "default_scale",
    "episode_scenario",
    "numpy_raising_context",
    "observation_space",
]
