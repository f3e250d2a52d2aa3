"""The agent's action and observation (:mod:`wiping.envs.env` describes them): the action's modes,
scales and check, and what it sets on the loop; the observation's layout, bounds, and its reading
from the run."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from wiping.config.scenario import Scenario
from wiping.envs.agent import AgentLaw
from wiping.errors import ActionError
from wiping.runner import ClosedLoop, Parts

ACTION_MODES = ("offset", "coupling", "error")
"""What the action is (:mod:`wiping.envs.env`)."""
OFFSET_SCALE_M = 0.02
"""Default scale of the ``"offset"`` action, m (and, times αz βz, of ``"coupling"``)."""
ERROR_SCALE = 500.0
"""Default scale of the ``"error"`` action, forcing units."""
OBSERVATION = {
    "phase": slice(0, 2),
    "force": slice(2, 5),
    "force_ref": slice(5, 6),
    "tool_pos": slice(6, 9),
    "tool_vel": slice(9, 12),
    "target": slice(12, 15),
}
"""Where each quantity sits in the observation vector."""
OBS_SIZE = 15
"""Length of the observation vector."""
POSITION_LIMIT_M = 3.0
"""Bound of the positions in the observation (the arm reaches about 1.3 m from its base), m."""
VELOCITY_LIMIT_M_S = 10.0
"""Bound of the tool velocity in the observation, m/s."""

# -- the action ---------------------------------------------------------------------------------


def action_space() -> spaces.Box:
    """One number in [−1, 1] (scaled by the env's ``action_scale``)."""
    return spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def default_scale(scenario: Scenario, action_mode: str) -> float:
    """The default ``action_scale`` of ``action_mode`` (:mod:`wiping.envs.env`)."""
    if action_mode == "offset":
        return OFFSET_SCALE_M
    if action_mode == "coupling":
        return scenario.dmp.alpha_z * scenario.dmp.beta * OFFSET_SCALE_M
    return ERROR_SCALE


def check_action(action: Any, action_scale: float, action_mode: str) -> float:
    """The action as a float, or a one-line :class:`~wiping.errors.ActionError` (the scale and
    the mode are named in the message)."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ActionError(f"action must be an array of shape (1,), got {action!r}") from None
    if a.shape != (1,):
        raise ActionError(f"action must have shape (1,), got shape {a.shape}")
    v = float(a[0])
    if not math.isfinite(v):
        raise ActionError(f"action must be finite, got {v}")
    if not -1.0 <= v <= 1.0:
        raise ActionError(
            f"action must be in [-1, 1] (scaled by action_scale = {action_scale:g} in "
            f"action_mode {action_mode!r}), got {v:g}"
        )
    return v


def apply_action(
    a: float, action_scale: float, action_mode: str, loop: ClosedLoop, agent: AgentLaw
) -> None:
    """Set the checked action ``a`` (in [−1, 1]) times ``action_scale`` where ``action_mode``
    puts it: the loop's target offset, or the agent's coupling term or error."""
    value = a * action_scale
    if action_mode == "offset":
        loop.target_offset = value
    elif action_mode == "coupling":
        agent.coupling = value
    else:
        agent.error = value


# -- the observation ----------------------------------------------------------------------------


def observation_space(scenario: Scenario) -> spaces.Box:
    """The observation's bounds: ±1 for the phase, ±2 × ``force.safety_limit_n`` for the force
    (the run stops at the limit; the filtered estimate may lag beyond it), [0, ``force.target_n``
    + ``force.amplitude_n``] for F0, ±:data:`POSITION_LIMIT_M` for positions and
    ±:data:`VELOCITY_LIMIT_M_S` for the velocity."""
    force = scenario.force
    limit = force.safety_limit_n
    low, high = np.empty(OBS_SIZE), np.empty(OBS_SIZE)
    bounds = {
        "phase": (-1.0, 1.0),
        "force": (-2.0 * limit, 2.0 * limit),
        "force_ref": (0.0, force.target_n + force.amplitude_n),
        "tool_pos": (-POSITION_LIMIT_M, POSITION_LIMIT_M),
        "tool_vel": (-VELOCITY_LIMIT_M_S, VELOCITY_LIMIT_M_S),
        "target": (-POSITION_LIMIT_M, POSITION_LIMIT_M),
    }
    for key, (lo, hi) in bounds.items():
        low[OBSERVATION[key]], high[OBSERVATION[key]] = lo, hi
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


def observe(
    scenario: Scenario, parts: Parts, loop: ClosedLoop, low: np.ndarray, high: np.ndarray
) -> np.ndarray:
    """The observation of the current state (:mod:`wiping.envs.env`), a new array clipped to
    [``low``, ``high``]: read from the series row the last tick recorded (the state after it), or
    from the cell before the first recorded tick."""
    dmp, series = parts.dmp, loop.series
    phase = dmp.phase
    o = np.empty(OBS_SIZE, dtype=np.float32)
    o[0], o[1] = math.sin(phase), math.cos(phase)
    o[5] = scenario.force.reference(phase)
    if series.n:
        r, i = series.data, series.n - 1
        o[2:5], o[6:9] = r["force_meas"][i], r["tool_pos"][i]
        o[9:12], o[12:15] = r["tool_vel"][i], r["target"][i]
    else:
        cell = parts.cell
        o[2:5], o[6:9] = cell.measured_force_world(), cell.tool_tip_pos()
        o[9:12] = cell.tool_tip_vel()
        if parts.frame is None:
            o[12:15] = dmp.y
        else:  # the DMP's 5 DOFs mapped to the tool tip's target (eq. (25c) or (25))
            pos, vel = np.zeros(3), np.zeros(3)
            parts.frame.target(dmp.y, dmp.yd, pos, vel)
            o[12:15] = pos
    np.minimum(o, high, out=o)  # (np.clip's dispatch alone costs about 10 µs)
    np.maximum(o, low, out=o)
    return o


__all__ = [
    "ACTION_MODES",
    "ERROR_SCALE",
    "OBSERVATION",
    "OBS_SIZE",
    "OFFSET_SCALE_M",
    "POSITION_LIMIT_M",
    "VELOCITY_LIMIT_M_S",
    "action_space",
    "apply_action",
    "check_action",
    "default_scale",
    "observation_space",
    "observe",
]
