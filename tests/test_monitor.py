"""The watch of every physics step and the joint-speed monitor (wiping.cell.monitor): the grace,
the reason's wording, the cell stopped by a scripted fast stroke in both tick loops, the torque
saturation of a hard push, an actuator without a ctrl range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.cell import CellConfig, ControlParams, WipingCell
from wiping.cell import loop as tick_loop
from wiping.cell.monitor import SpeedMonitor, fill_limits, watch_steps
from wiping.control.workspace import Dims, Workspace
from wiping.errors import JointSpeedLimitError
from wiping.scene.builder import SceneParams, build_model
from wiping.scene.robots import get_robot

QD_MAX = get_robot("iiwa14").qd_max
"""The iiwa 14's rated joint speeds (joint 4: 75 deg/s)."""


def _monitor(grace_s: float = 0.005, stop: bool = True) -> tuple[SpeedMonitor, np.ndarray]:
    watch = np.zeros((4, 3))
    return SpeedMonitor(watch, QD_MAX, 0.001, stop, grace_s), watch


def _tick(monitor: SpeedMonitor, watch: np.ndarray, ratios: list[float], joint: int = 3) -> None:
    watch[:, 0] = ratios
    watch[:, 1] = joint
    monitor.after_tick()


def test_a_single_step_over_the_rating_does_not_stop_it() -> None:
    monitor, watch = _monitor()
    _tick(monitor, watch, [0.9, 1.5, 0.9, 0.9])
    assert monitor.over_steps == 0
    _tick(monitor, watch, [0.9, 0.9, 0.9, 1.5])
    assert monitor.over_steps == 1
    assert monitor.over_seconds == pytest.approx(0.001)
    _tick(monitor, watch, [0.9, 0.9, 0.9, 0.9])
    assert monitor.over_steps == 0


def test_more_steps_over_than_the_grace_stop_it_across_ticks() -> None:
    """5 ms of grace at 1 kHz: five consecutive steps over pass, the sixth stops; the count
    runs on from one tick into the next."""
    monitor, watch = _monitor()
    assert monitor.grace_steps == 5
    _tick(monitor, watch, [0.9, 0.9, 1.01, 1.02])
    _tick(monitor, watch, [1.03, 1.04, 1.05, 0.9])  # five in a row, then back within
    assert monitor.over_steps == 0
    _tick(monitor, watch, [0.9, 0.9, 0.9, 1.02])
    _tick(monitor, watch, [1.03, 1.04, 1.05, 1.08])
    assert monitor.over_steps == 5
    with pytest.raises(JointSpeedLimitError) as exc:
        _tick(monitor, watch, [1.0827, 0.9, 0.9, 0.9])
    assert exc.value.reason == (
        "joint 4 at 81.2 deg/s exceeds its rated 75 deg/s for 6 ms (control.joint_speed_stop)"
    )
    assert monitor.over_steps == 6


def test_the_reason_is_of_the_step_that_stops_it() -> None:
    monitor, watch = _monitor()
    _tick(monitor, watch, [1.2, 1.2, 1.2, 1.2])
    watch[:, 0] = [1.1, 1.3, 2.0, 0.5]
    watch[:, 1] = [0, 0, 5, 5]
    with pytest.raises(JointSpeedLimitError) as exc:
        monitor.after_tick()
    assert exc.value.reason == (
        "joint 1 at 110.5 deg/s exceeds its rated 85 deg/s for 6 ms (control.joint_speed_stop)"
    )
    assert monitor.over_steps == 6


def test_without_grace_the_first_step_over_stops_and_off_it_only_counts() -> None:
    monitor, watch = _monitor(grace_s=0.0)
    with pytest.raises(JointSpeedLimitError, match=r"for 1 ms \(control.joint_speed_stop\)$"):
        _tick(monitor, watch, [0.5, 1.001, 0.5, 0.5])
    monitor, watch = _monitor(stop=False)
    for _ in range(10):
        _tick(monitor, watch, [2.0, 2.0, 2.0, 2.0])
    assert monitor.over_steps == 40
    assert monitor.tick_peak() == 2.0


def test_the_watch_of_steps_in_numpy() -> None:
    """The fastest joint against its rating, which one, and a torque on or outside its range;
    an actuator without a range (±inf) never saturates."""
    inv = 1.0 / np.array([1.0, 2.0, 4.0])
    ranges = np.array([[-10.0, 10.0], [-5.0, 5.0], [-math.inf, math.inf]])
    qvel = np.array([[0.5, -3.0, 2.0], [0.1, 0.1, 0.1], [0.0, 0.0, 0.0]])
    ctrl = np.array([[10.0, 0.0, 0.0], [0.0, -5.1, 0.0], [0.0, 0.0, 1e300]])
    out = np.zeros((3, 3))
    watch_steps(qvel, ctrl, inv, ranges, out)
    np.testing.assert_array_equal(out, [[1.5, 1.0, 1.0], [0.1, 0.0, 1.0], [0.0, 0.0, 0.0]])


def test_an_actuator_that_is_not_ctrllimited_never_saturates() -> None:
    model = build_model(SceneParams())
    model.actuator_ctrllimited[2] = 0
    ws = Workspace(Dims(model.nu, model.nv, 4))
    fill_limits(ws, model, QD_MAX)
    np.testing.assert_array_equal(ws["ctrl_range"][2], [-math.inf, math.inf])
    np.testing.assert_array_equal(ws["ctrl_range"][3], [-176.0, 176.0])
    np.testing.assert_allclose(ws["qd_max_inv"] * np.asarray(QD_MAX), 1.0)


def _fast_stroke(cell: WipingCell, ticks: int = 500) -> tuple[float, int]:
    """±0.12 m at 1 Hz along x in the air, twice the paper's stroke speed: the IK keeps its
    reference within 0.95 of the ratings, the arm's elbow overshoots them (about 1.05 rated).
    Returns the largest :meth:`WipingCell.tick_speed_ratio` and the most consecutive physics
    steps over a rating."""
    centre = np.array([0.55, 0.0, 0.45])
    cell.move_to(centre, 0.3)
    peak, longest = 0.0, 0
    for k in range(ticks):
        t = (k + 1) * cell.task_dt
        cell.set_target(centre + np.array([0.12 * math.sin(2.0 * math.pi * t), 0.0, 0.0]))
        cell.step_task()
        assert cell.tick_speed_ratio() >= cell.joint_speed_ratio()
        peak = max(peak, cell.tick_speed_ratio())
        longest = max(longest, cell.speed_monitor.over_steps)
    return peak, longest


@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_a_fast_stroke_stops_the_cell_in_both_loops_alike(
    monkeypatch: pytest.MonkeyPatch, loop: str
) -> None:
    monkeypatch.setenv(tick_loop.ENV, loop)
    cell = WipingCell(CellConfig())
    with pytest.raises(JointSpeedLimitError) as exc:
        _fast_stroke(cell)
    assert exc.value.reason == (
        "joint 4 at 75.4 deg/s exceeds its rated 75 deg/s for 6 ms (control.joint_speed_stop)"
    )
    assert cell.data.time == pytest.approx(0.556, abs=1e-9)  # the same tick in both
    assert cell.speed_monitor.over_steps == 6


def test_a_longer_grace_or_the_monitor_off_let_the_stroke_run() -> None:
    """The same stroke stays over the rating for much longer than 100 ms: the longest grace
    lets it on only for a while; with the monitor off it runs, the ratio shows it."""
    long_grace = WipingCell(CellConfig(control=ControlParams(joint_speed_grace_s=0.1)))
    with pytest.raises(JointSpeedLimitError, match=r"for 101 ms \(control.joint_speed_stop\)$"):
        _fast_stroke(long_grace)
    off = WipingCell(CellConfig(control=ControlParams(joint_speed_stop=False)))
    peak, longest = _fast_stroke(off)
    assert 1.03 < peak < 1.15
    assert longest > 200
    off.reset()
    assert (off.tick_speed_ratio(), off.speed_monitor.over_steps) == (0.0, 0)


@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_a_hard_push_saturates_the_torques(monkeypatch: pytest.MonkeyPatch, loop: str) -> None:
    """400 N sideways on the sponge: the law asks more than the drives' ranges (MuJoCo clamps
    it), counted per physics step; 100 N does not."""
    monkeypatch.setenv(tick_loop.ENV, loop)
    counts = []
    for push in (100.0, 400.0):
        cell = WipingCell(CellConfig(control=ControlParams(joint_speed_stop=False)))
        cell.move_to(np.array([0.55, 0.0, 0.45]), 0.2)
        cell.apply_tool_force(np.array([0.0, push, 0.0]))
        saturated = 0
        for _ in range(100):
            cell.step_task()
            saturated += cell.tick_saturated_steps()
        counts.append(saturated)
    assert counts == [0, 294]
