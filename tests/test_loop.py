"""The tick loop behind one interface (wiping.cell.loop): the Python reference and the compiled
tick give the same ticks and runs, the choice between them, the stability check in both, and
the tick's memory fixed for its cell."""

from __future__ import annotations

import numpy as np
import pytest

from wiping.app.experiment import run_method
from wiping.cell import CellConfig, ControlParams, WipingCell
from wiping.cell import loop as tick_loop
from wiping.cell.loop import PythonLoop
from wiping.cell.physics_loop import PhysicsLoop
from wiping.config.load import load_scenario
from wiping.control.sensor import SensorParams
from wiping.errors import ConfigError, DivergenceError

from helpers import LOOP_TABLE_Z, loop_cell, loop_wipe


@pytest.mark.parametrize(
    ("control", "sensor"),
    [
        ({}, SensorParams()),  # 0.2 N noise (batches of 1024 samples), 20 Hz filter
        ({"setpoint_mode": "hold"}, SensorParams(noise_std_n=0.0, filter_order=0)),
        ({"feedforward": False, "dynamics_every": 1}, SensorParams(filter_order=2)),
        ({"task_hz": 500.0}, SensorParams()),  # 2 physics steps per tick
        ({"task_hz": 125.0}, SensorParams()),  # 8
    ],
)
def test_compiled_and_python_loops_give_the_same_ticks(
    monkeypatch: pytest.MonkeyPatch, control: dict[str, object], sensor: SensorParams
) -> None:
    """1.7 s of ticks (the last second wiping in contact): the state, torques, the watch of every
    physics step (the fastest joint against its rating, which one, a torque saturated) and the
    F/T estimate of every tick agree between the two loops to rounding (the products' terms are
    summed in another order, Λ is inverted by another elimination). The monitor does not stop
    the stroke (without the feed-forward it takes the elbow past its rating)."""
    control = {**control, "joint_speed_stop": False}
    a = loop_wipe(loop_cell(monkeypatch, "python", sensor, **control), 250)
    b = loop_wipe(loop_cell(monkeypatch, "compiled", sensor, **control), 250)
    scale = np.maximum(np.abs(a).max(axis=0), 1e-3)
    assert (np.abs(b - a) / scale).max() < 1e-10
    assert np.abs(a[:, -6:-3]).max() > 3.0  # in contact: the wrench is not trivially equal
    steps = round(1000.0 / float(control.get("task_hz", 250.0)))  # type: ignore[arg-type]
    watch_a, watch_b = (x[:, -6 - 3 * steps : -6].reshape(-1, steps, 3) for x in (a, b))
    np.testing.assert_array_equal(watch_b[..., 1:], watch_a[..., 1:])  # the joint, saturated
    assert 0.5 < watch_a[..., 0].max() < 1.2  # the ratio: not trivially equal


@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_the_stability_check_stops_both_loops_alike(
    monkeypatch: pytest.MonkeyPatch, loop: str
) -> None:
    """The compiled loop's pre-check hands over to the cell's check, which words the reason: a
    force over the safety limit, at the same tick in both (a MuJoCo warning:
    tests/test_cell.py)."""
    monkeypatch.setenv(tick_loop.ENV, loop)
    cell = WipingCell(CellConfig(safety_limit_n=20.0))
    target = np.array([0.55, 0.0, LOOP_TABLE_Z - 0.035])  # far too deep
    with pytest.raises(DivergenceError) as exc:
        cell.move_to(target, 2.0)
    assert exc.value.reason == "measured contact force 20.1 N exceeds the safety limit of 20 N"
    assert cell.data.time == pytest.approx(1.44, abs=1e-9)  # the same tick in both


def test_the_pseudoinverse_projector_runs_the_python_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    assert isinstance(loop_cell(monkeypatch, "auto", projector="pseudoinverse").loop, PythonLoop)
    with pytest.raises(ConfigError) as err:
        loop_cell(monkeypatch, "compiled", projector="pseudoinverse")
    assert str(err.value) == (
        'the compiled physics loop cannot be used: the projector is "pseudoinverse" (the loop '
        'implements the "dynamic" one)'
    )


def test_the_exact_law_and_the_python_choice_use_the_python_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``torque_law = "exact"`` has no linearised rows to hand over; ``python`` is asked for."""
    assert isinstance(loop_cell(monkeypatch, "python").loop, PythonLoop)
    exact = loop_cell(monkeypatch, "auto", torque_law="exact")
    exact.step_task()
    assert np.isfinite(exact.data.qpos).all()


def test_a_cells_tick_memory_is_fixed(monkeypatch: pytest.MonkeyPatch) -> None:
    """The impedance, the sensor and the loop of a cell share one workspace for ticks of its
    physics steps: a linearisation or a block of another size is refused (it would move memory
    the compiled tick holds), while a component on its own resizes its own."""
    cell = loop_cell(monkeypatch, "compiled")
    assert cell.impedance.workspace is cell.sensor.workspace is cell.workspace
    with pytest.raises(ConfigError) as err:
        cell.impedance.linearize(2)
    assert str(err.value) == "the tick's buffers are its cell's, for 4 physics steps a tick; got 2"
    with pytest.raises(ConfigError, match=r"for 4 physics steps a tick; got 8$"):
        cell.sensor.resize(8)
    cell.step_task()
    assert np.isfinite(cell.data.qpos).all()


def test_the_argument_overrides_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(tick_loop.ENV, "python")
    assert isinstance(WipingCell(CellConfig(), physics_loop="auto").loop, PhysicsLoop)
    monkeypatch.setenv(tick_loop.ENV, "compiled")
    assert isinstance(WipingCell(CellConfig(), physics_loop="python").loop, PythonLoop)


def test_bad_choices_are_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(tick_loop.ENV, "fast")
    with pytest.raises(ConfigError) as err:
        WipingCell(CellConfig())
    assert str(err.value) == (
        "WIPING_PHYSICS_LOOP must be one of auto, compiled, python, got 'fast'"
    )
    with pytest.raises(ConfigError) as err:
        WipingCell(CellConfig(), physics_loop="C")
    assert str(err.value) == "physics_loop must be one of auto, compiled, python, got 'C'"
    exact = CellConfig(control=ControlParams(torque_law="exact"))
    with pytest.raises(ConfigError) as err:
        WipingCell(exact, physics_loop="compiled")
    assert str(err.value) == (
        'the compiled physics loop cannot be used: it runs the "linearized" torque law, not "exact"'
    )


@pytest.mark.parametrize("name", ["tilted_compare", "coaching_force"])
def test_both_loops_give_the_same_series_of_a_run(
    monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    """Two periods of a scenario, the whole closed loop (DMP, laws, IK) on top of each tick loop:
    every recorded series agrees to rounding."""
    sc = load_scenario(name, ["task.periods=2"])
    runs = []
    for loop in ("python", "compiled"):
        monkeypatch.setenv(tick_loop.ENV, loop)
        runs.append(run_method(sc, sc.methods[-1]).series)
    python, compiled = runs
    assert python.keys() == compiled.keys()
    for key, a in python.items():
        b = compiled[key]
        assert a.shape == b.shape, key
        if a.dtype.kind == "f" and a.size:
            scale = max(float(np.nanmax(np.abs(a))), 1e-3)
            np.testing.assert_allclose(b, a, rtol=0.0, atol=1e-8 * scale, err_msg=key)
        else:
            np.testing.assert_array_equal(b, a, err_msg=key)
