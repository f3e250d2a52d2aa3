"""The making of an episode (:mod:`wiping.envs.env`): the scenario with its overrides, the run's
parts with the agent's law on the normal DOF, the stages before adaptation, and the numpy context
the steps' ticks run in."""

from __future__ import annotations

import contextvars
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wiping.config.io import apply_overrides, from_mapping, to_mapping
from wiping.config.load import load_scenario
from wiping.config.scenario import METHODS, Scenario
from wiping.envs.agent import AgentLaw
from wiping.errors import ConfigError, DivergenceError, JointSpeedLimitError
from wiping.runner import NUMERIC_ERRORS, ClosedLoop, Parts, assemble, numeric_errors_raised
from wiping.runner.stages import demonstrate, settle, start_adaptation, warm_up

NO_LAW = "none"
"""``method`` that switches the scenario's force law off (the agent replaces it)."""


def episode_scenario(scenario: str | Path | Scenario, sets: Sequence[str] | str | None) -> Scenario:
    """A scenario (bundled name, TOML path or :class:`Scenario`) with ``--set``-style overrides;
    bad ones raise the command line's one-line :class:`~wiping.errors.ConfigError`."""
    if isinstance(scenario, Scenario):
        if not sets:
            return scenario
        return from_mapping(Scenario, apply_overrides(to_mapping(scenario), sets, Scenario))
    if not isinstance(scenario, (str, Path)):
        raise ConfigError(f"scenario must be a name, a TOML path or a Scenario, got {scenario!r}")
    return load_scenario(scenario, sets)


def numpy_raising_context() -> contextvars.Context | None:
    """A context in which numpy raises its floating-point errors (overflow, division by zero,
    invalid), for the steps' ticks: numpy ≥ 2 keeps its error state in a context variable, so the
    caller's own state is untouched, and running a step in it costs nothing, where entering
    :func:`~wiping.runner.numeric_errors_raised` costs about 15 µs a step (6 % of a tick).
    ``None`` where numpy keeps the state per thread (numpy 1): the steps then enter that.

    Unlike that context it does not turn other :class:`RuntimeWarning` s into errors (Python's
    warning filters are process-wide); the loop's floating-point work is numpy's or Python's
    ``float`` (which raises by itself). ``reset`` runs in the runner's context.
    """
    before = np.geterr()
    ctx = contextvars.copy_context()
    ctx.run(np.seterr, over="raise", divide="raise", invalid="raise")
    if np.geterr() != before:  # the state is the thread's: undo
        np.seterr(**before)
        return None
    return ctx


def build_episode(
    scenario: Scenario, method: str, action_mode: str, *, visual: bool
) -> tuple[Parts, ClosedLoop, AgentLaw]:
    """Assemble the parts with the agent on the normal DOF and run the stages before adaptation
    (:mod:`wiping.runner.stages`).

    Args:
        scenario: the episode's scenario (its seed the episode's).
        method: :data:`NO_LAW` (the agent replaces the force law) or a law's name (kept, the
            agent adds to it).
        action_mode: the env's action mode (``"error"``: the agent's error is learnt from).
        visual: build the cell for rendering.

    Returns:
        The parts, their closed loop, started into adaptation, and the agent's law.

    Raises:
        DivergenceError: the run diverged before adaptation began (the stage named); its
            subclass :class:`~wiping.errors.JointSpeedLimitError` when the joint-speed monitor
            stopped it.
    """
    stage = "set-up"
    try:
        with numeric_errors_raised():
            law = METHODS[-1] if method == NO_LAW else method
            parts = assemble(scenario, law, visual=visual)
            force_law = parts.laws[0]
            agent = AgentLaw(
                force_law.dof,
                inner=None if method == NO_LAW else force_law,
                learns=action_mode == "error",
            )
            parts.laws[0] = agent
            parts.method = method
            loop = ClosedLoop(parts)
            stage = "settle"
            settle(parts)
            stage = "demonstration" if parts.demo_ticks else "warm-up"
            if parts.demo_ticks:
                demonstrate(loop)
            else:
                warm_up(parts, loop.govern)
            start_adaptation(loop)
    except JointSpeedLimitError as exc:
        raise JointSpeedLimitError(
            f"the episode was stopped at the joint-speed limit during the {stage} stage: {exc}"
        ) from exc
    except DivergenceError as exc:
        raise DivergenceError(f"the episode diverged during the {stage} stage: {exc}") from exc
    except NUMERIC_ERRORS as exc:
        raise DivergenceError(
            f"the episode diverged during the {stage} stage: floating-point error ({exc})"
        ) from exc
    return parts, loop, agent


__all__ = ["NO_LAW", "build_episode", "episode_scenario", "numpy_raising_context"]
