"""Run a scenario: the closed loop from sensor to DMP weights to target to torque.

Data flow of one task tick (``control.task_hz``, default 250 Hz), in this order
(:mod:`wiping.runner.loop`)::

    cell sensors ──► Observation ──► laws (normal DOF: force law; x, y: coaching) ─► DMP update
    (F/T, pose, camera)              eqs. (10)–(19)                                eqs. (6)–(9)
        ▲                                                                              │
        │                                                                              ▼
    physics + impedance (1 kHz) ◄── IK (mink) ◄── target y, ẏ ◄── DMP step, eqs. (1)–(5)

The package, in the order a run uses it: :mod:`~wiping.runner.assembly` builds the parts from the
scenario, :mod:`~wiping.runner.stages` runs the stages (settle, warm-up or demonstration,
adaptation), :mod:`~wiping.runner.loop` is one tick, :mod:`~wiping.runner.result` the recorded
series; the per-run metrics come from :func:`wiping.metrics.run_metrics`.

A run that goes unstable stops, is marked ``diverged`` with the reason and the time on the run's
clock, and keeps the data recorded until then.
"""

from __future__ import annotations

import time

from wiping import metrics
from wiping.errors import DivergenceError
from wiping.perception import FrameObserver
from wiping.runner.assembly import Parts, assemble
from wiping.runner.loop import ClosedLoop, OnTick
from wiping.runner.result import SERIES_1D, SERIES_3D, RunResult
from wiping.runner.stages import Progress, adapt, demonstrate, settle, warm_up
from wiping.scenario import Scenario


def run_method(
    scenario: Scenario,
    method: str,
    *,
    name: str | None = None,
    on_tick: OnTick | None = None,
    progress: Progress | None = None,
    on_frame: FrameObserver | None = None,
) -> RunResult:
    """Run ``scenario`` with force law ``method``; see the module docstring.

    Args:
        scenario: the scenario (validated).
        method: one of the scenario's methods.
        name: the run's name (default: ``method``).
        on_tick: called after every recorded task tick with the cell and the run time (for
            recorders and viewers); it must not change the cell.
        progress: called with the completed fraction (0..1) about 100 times per run.
        on_frame: called with every camera frame (``coaching.perception = "camera"``); the
            frame's image buffer is reused afterwards.

    Returns:
        The run's series (with the camera's per-frame ``camera_*`` arrays when it has one),
        metrics and status.

    Raises:
        WipingError: the scenario needs the camera and there is no offscreen OpenGL (one line,
            before anything runs).
    """
    t_start = time.perf_counter()
    parts = assemble(scenario, method, on_frame)
    result = RunResult(name=name or method, method=method, coached_periods=coached(parts))
    loop = ClosedLoop(parts, on_tick)
    try:
        _run_stages(parts, loop, result, progress)
    finally:
        if parts.perception is not None:
            parts.perception.close()
    if progress is not None:
        progress(1.0)
    result.series = loop.series.finish(scenario.surface)
    if parts.perception is not None:
        result.series.update(parts.perception.log())
        result.camera_seconds = parts.perception.seconds
    result.metrics = metrics.run_metrics(scenario, result.series, result.coached_periods)
    result.wall_seconds = time.perf_counter() - t_start
    return result


def _run_stages(
    parts: Parts, loop: ClosedLoop, result: RunResult, progress: Progress | None
) -> None:
    """Settle, warm-up or demonstration, adaptation; a divergence marks ``result``."""
    stage = "settle"
    try:
        settle(parts)
        stage = "demonstration"
        if parts.demo_ticks:
            demonstrate(loop, progress)
        else:
            stage = "warm-up"
            warm_up(parts)
        stage = "adaptation"
        adapt(loop, progress)
    except DivergenceError as exc:
        result.status = "diverged"
        where = f"at t = {loop.t:.3f} s" if stage in ("demonstration", "adaptation") else ""
        result.reason = f"{exc.reason} {where or f'during the {stage} stage'}"


def coached(parts: Parts) -> tuple[int, ...]:
    """The adaptation periods in which the tutor pushes or shows the markers."""
    tutor = parts.tutor
    if tutor.markers is not None:
        return tuple(range(tutor.markers.first_period, tutor.markers.last_period + 1))
    return tutor.pushed_periods


__all__ = [
    "SERIES_1D",
    "SERIES_3D",
    "ClosedLoop",
    "OnTick",
    "Parts",
    "Progress",
    "RunResult",
    "assemble",
    "coached",
    "run_method",
]
