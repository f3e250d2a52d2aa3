"""What a cell watches at every physics step: its joints' speeds against their ratings and its
torques against their ranges; the joint-speed monitor that stops it (:class:`SpeedMonitor`).

After every physics step both tick loops (:mod:`wiping.cell.loop`) write one row of the
workspace's ``watch`` buffer (:mod:`wiping.control.layout`): the arm's fastest joint against its
rated speed, ``max_i |q̇_i| / q̇max_i`` over the arm's n joints (the robot spec's
:attr:`~wiping.scene.robots.RobotSpec.qd_max`), which ``i`` that is (0-based), and 1 when any
actuator's ``ctrl``, as the torque law computed it, lies on or outside its ``ctrlrange`` (the
torque saturates: MuJoCo clamps it in ``mj_step2``; an actuator that is not ``ctrllimited`` never
saturates), else 0. :func:`watch_steps` computes the rows in NumPy (the Python loop's); the
compiled loop computes the same numbers in C (``watch_step`` of ``_physics_loop.c``), after each
``mj_step2``. The ratings and ranges are constants of the workspace that the cell fills once
(:func:`fill_limits`).

A real controller stops the arm when a joint is too fast for a few milliseconds. The cell's
:class:`SpeedMonitor` reads the watch after every task tick (in Python, step by step only when
the tick's fastest step was above a rating) and counts the consecutive physics steps with a joint
above its rating; when there are more than ``control.joint_speed_grace_s · physics_hz`` of them
and ``control.joint_speed_stop`` is set, it raises :class:`~wiping.errors.JointSpeedLimitError`
naming the joint, its speed and how long it was over.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from wiping.control.workspace import Workspace
from wiping.errors import JointSpeedLimitError


def fill_limits(workspace: Workspace, model: mujoco.MjModel, qd_max: Sequence[float]) -> None:
    """The watch's constants into ``workspace``: ``1 / q̇max_i`` of the arm's joints and each
    actuator's ``[lo, hi]`` (``[−inf, inf]`` for one that is not ``ctrllimited``)."""
    workspace["qd_max_inv"][...] = 1.0 / np.asarray(qd_max, dtype=float)
    limited = np.asarray(model.actuator_ctrllimited, dtype=bool)[:, None]
    unlimited = np.array([-math.inf, math.inf])
    workspace["ctrl_range"][...] = np.where(limited, model.actuator_ctrlrange, unlimited)


def watch_steps(
    qvel: np.ndarray, ctrl: np.ndarray, qd_max_inv: np.ndarray, ctrl_range: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """The watch's rows (module docstring) of the physics steps whose arm velocities are the rows
    of ``qvel`` and whose torques (as the law wrote them) the rows of ``ctrl``, into ``out``."""
    ratio = np.abs(qvel * qd_max_inv)
    out[:, 0] = ratio.max(axis=1)
    out[:, 1] = ratio.argmax(axis=1)
    out[:, 2] = ((ctrl <= ctrl_range[:, 0]) | (ctrl >= ctrl_range[:, 1])).any(axis=1)


class SpeedMonitor:
    """The joint-speed monitor of one cell, on its ``watch`` buffer (module docstring).

    Args:
        watch: the workspace's ``watch`` buffer (one row per physics step of a tick).
        qd_max: the arm's rated joint speeds, rad/s.
        physics_dt: the physics step, s.
        stop: ``control.joint_speed_stop``: whether it stops the cell.
        grace_s: ``control.joint_speed_grace_s``.
    """

    def __init__(
        self,
        watch: np.ndarray,
        qd_max: Sequence[float],
        physics_dt: float,
        stop: bool = True,
        grace_s: float = 0.005,
    ) -> None:
        self._watch = watch
        self._ratio, self._joint, self._saturated = watch[:, 0], watch[:, 1], watch[:, 2]
        self._qd_max = [float(q) for q in qd_max]
        self.physics_dt = physics_dt
        self.stop = stop
        """Whether it stops the cell (``control.joint_speed_stop``)."""
        self.grace_steps = math.floor(grace_s / physics_dt + 1e-9)
        """The consecutive physics steps over a rating that are let pass; one more stops."""
        self.over_steps = 0
        """The consecutive physics steps, up to the last tick's end, with a joint over its
        rating (0: the last step was within every rating)."""

    @property
    def over_seconds(self) -> float:
        """:attr:`over_steps` as time, s."""
        return self.over_steps * self.physics_dt

    def reset(self) -> None:
        """No step watched yet: the watch zeroed, nothing over a rating."""
        self._watch[...] = 0.0
        self.over_steps = 0

    def tick_peak(self) -> float:
        """The largest ratio of the last tick's physics steps."""
        peak: float = max(self._ratio.tolist())
        return peak

    def tick_saturated_steps(self) -> int:
        """The last tick's physics steps with any actuator's torque saturated."""
        return round(sum(self._saturated.tolist()))

    def after_tick(self) -> None:
        """Count the last tick's steps over a rating (only when one was).

        Raises:
            JointSpeedLimitError: :attr:`stop` is set and a joint has been over its rating for
                more than :attr:`grace_steps` consecutive physics steps.
        """
        ratios = self._ratio.tolist()
        if not max(ratios) > 1.0:
            self.over_steps = 0
            return
        over = self.over_steps
        for i, r in enumerate(ratios):
            if not r > 1.0:
                over = 0
                continue
            over += 1
            if self.stop and over > self.grace_steps:
                self.over_steps = over
                raise JointSpeedLimitError(self._reason(i, over))
        self.over_steps = over

    def _reason(self, step: int, over: int) -> str:
        joint = round(self._joint.item(step))
        rated = self._qd_max[joint]
        speed = math.degrees(self._ratio.item(step) * rated)
        ms = round(over * self.physics_dt * 1e3, 3)
        return (
            f"joint {joint + 1} at {speed:.1f} deg/s exceeds its rated "
            f"{math.degrees(rated):.4g} deg/s for {ms:g} ms (control.joint_speed_stop)"
        )


__all__ = ["SpeedMonitor", "fill_limits", "watch_steps"]
