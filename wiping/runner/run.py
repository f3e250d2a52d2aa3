"""One run of the closed loop: assemble the parts, run the stages, keep what was recorded.

A run that goes unstable stops, is marked ``diverged`` with the reason and the time on the run's
clock, and keeps the data recorded until then. Unstable means: the cell's checks (NaN, the force
limit, a MuJoCo warning, no IK solution; :class:`~wiping.errors.DivergenceError`) or a
floating-point overflow, division by zero or invalid operation anywhere in the loop (numpy's
errors are raised, not warned, while a run steps, and a :class:`RuntimeWarning` or Python's
:class:`OverflowError` counts the same), so that no warning reaches the console. A run that the
joint-speed monitor stops (a joint above its rated speed for longer than
``control.joint_speed_grace_s``: :class:`~wiping.errors.JointSpeedLimitError`) is marked
``joint_speed_limit`` (:data:`JOINT_SPEED_LIMIT`) in the same way.
"""

from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Iterator

import numpy as np

from wiping.config.scenario import Scenario
from wiping.errors import DivergenceError, JointSpeedLimitError
from wiping.perception import FrameObserver
from wiping.runner.assembly import Parts, assemble
from wiping.runner.dirt import wipe
from wiping.runner.loop import ClosedLoop, OnTick
from wiping.runner.result import RunResult, Series
from wiping.runner.stages import Progress, adapt, demonstrate, settle, warm_up
from wiping.scene.dirt import face_footprint

JOINT_SPEED_LIMIT = "joint_speed_limit"
"""The status of a run the joint-speed monitor stopped (``control.joint_speed_stop``)."""


def loop_series(parts: Parts, loop: ClosedLoop) -> dict[str, np.ndarray]:
    """The series a closed loop recorded (:meth:`Series.finish`) and, with the flat pad, its
    pressure distribution ``patch_forces`` (n, elements), N, and its face ``face_params`` (for
    the figure): a run's series, and a Gymnasium episode's."""
    scenario, patch = parts.scenario, parts.patch
    shape = scenario.tool.face_shape
    series = loop.series.finish(scenario.surface, None if patch is None else shape)
    if patch is not None:
        series["patch_forces"] = np.array(loop.patch_forces).reshape(-1, patch.n)
        series["face_params"] = face_footprint(shape).params()
    return series


def simulate(
    scenario: Scenario,
    method: str,
    *,
    name: str | None = None,
    on_tick: OnTick | None = None,
    progress: Progress | None = None,
    on_frame: FrameObserver | None = None,
    visual: bool | None = None,
) -> RunResult:
    """Run ``scenario`` with force law ``method``: the closed loop and what it records, the
    metrics left empty (:func:`wiping.app.experiment.run_method` adds them).

    Args:
        scenario: the scenario (validated).
        method: one of the scenario's methods.
        name: the run's name (default: ``method``).
        on_tick: called after every recorded task tick with the cell and the run time (for
            recorders and viewers); it must not change the cell.
        progress: called with the completed fraction (0..1) about 100 times per run.
        on_frame: called with every camera frame (``coaching.perception = "camera"``); the
            frame's image buffer is reused afterwards.
        visual: whether the cell's model keeps the geoms that only show, for ``on_tick``
            observers that render it (:class:`~wiping.cell.WipingCell`: the physics is the same
            to the bit, a fifth faster without). Default: when there is an ``on_tick``. The
            camera of a gesture scenario always has them.

    Returns:
        The run's series (with the camera's per-frame ``camera_*`` arrays when it has one, and
        the dirt layer's maps when the scenario has one) and status.

    Raises:
        WipingError: the scenario needs the camera and there is no offscreen OpenGL (one line,
            before anything runs).
    """
    t_start = time.perf_counter()
    try:
        with _numeric_errors_raised():  # the set-up computes too (the DMP's batch fit)
            keep = on_tick is not None if visual is None else visual
            parts = assemble(scenario, method, on_frame, visual=keep)
    except NUMERIC_ERRORS as exc:
        result = RunResult(name=name or method, method=method, status="diverged")
        result.reason = f"floating-point error ({exc}) during the set-up"
        result.series = Series(0).finish(scenario.surface)
        return result
    result = RunResult(name=name or method, method=method, coached_periods=coached(parts))
    result.normal_estimated = scenario.orientation.estimated
    loop = ClosedLoop(parts, on_tick)
    try:
        _run_stages(parts, loop, result, progress)
    finally:
        if parts.perception is not None:
            parts.perception.close()
    if progress is not None:
        progress(1.0)
    result.series = loop_series(parts, loop)
    if parts.perception is not None:
        result.series.update(parts.perception.log())
        result.camera_seconds = parts.perception.seconds
    if scenario.coverage is not None:  # the dirt layer, wiped with the recorded truth
        result.dirt_seconds = wipe(scenario, parts.demo, result.series)
    result.wall_seconds = time.perf_counter() - t_start
    return result


def _run_stages(
    parts: Parts, loop: ClosedLoop, result: RunResult, progress: Progress | None
) -> None:
    """Settle, warm-up or demonstration, adaptation; a divergence (or the joint-speed monitor's
    stop: status ``joint_speed_limit``) marks ``result``."""
    stage = "settle"
    reason: str | None = None
    status = "diverged"
    try:
        with _numeric_errors_raised():
            settle(parts)
            stage = "demonstration"
            if parts.demo_ticks:
                demonstrate(loop, progress)
            else:
                stage = "warm-up"
                warm_up(parts, loop.govern)
            stage = "adaptation"
            adapt(loop, progress)
    except DivergenceError as exc:
        reason = exc.reason
        if isinstance(exc, JointSpeedLimitError):
            status = JOINT_SPEED_LIMIT
    except NUMERIC_ERRORS as exc:
        reason = f"floating-point error ({exc})"
    if reason is not None:
        result.status = status
        where = f"at t = {loop.t:.3f} s" if stage in ("demonstration", "adaptation") else ""
        result.reason = f"{reason} {where or f'during the {stage} stage'}"


NUMERIC_ERRORS = (FloatingPointError, OverflowError, RuntimeWarning)
"""What a floating-point overflow, invalid operation or division by zero raises in a run."""


@contextlib.contextmanager
def _numeric_errors_raised() -> Iterator[None]:
    """numpy's floating-point errors and any :class:`RuntimeWarning` raised, not printed."""
    with np.errstate(over="raise", divide="raise", invalid="raise"), warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        yield


numeric_errors_raised = _numeric_errors_raised
"""The context of a run's set-up and stages (numpy's errors and :class:`RuntimeWarning` raised
as :data:`NUMERIC_ERRORS`), for a caller that runs the stages itself (:mod:`wiping.envs`)."""


def coached(parts: Parts) -> tuple[int, ...]:
    """The adaptation periods in which the tutor pushes or shows the markers."""
    tutor = parts.tutor
    if tutor.markers is not None:
        return tuple(range(tutor.markers.first_period, tutor.markers.last_period + 1))
    return tutor.pushed_periods
