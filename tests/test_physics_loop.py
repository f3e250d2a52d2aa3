"""The compiled physics steps of a tick (wiping.cell.physics_loop): built, used by default, the
same numbers as the Python loop, MuJoCo's errors raised, the environment switch."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from wiping.cell import CellConfig, ControlParams, WipingCell, physics_loop
from wiping.control.sensor import SensorParams
from wiping.errors import ConfigError, DivergenceError
from wiping.scene.builder import SceneParams
from wiping.scene.tool import ToolParams

TABLE_Z = 0.35


def _cell(
    monkeypatch: pytest.MonkeyPatch,
    loop: str,
    sensor: SensorParams | None = None,
    **control: object,
) -> WipingCell:
    """A cell with μ = 0.3 whose loop is chosen by the environment variable."""
    monkeypatch.setenv(physics_loop.ENV, loop)
    config = CellConfig(
        scene=SceneParams(tool=ToolParams(friction=0.3)),
        sensor=sensor or SensorParams(),
        control=ControlParams(**control),
    )
    return WipingCell(config)


def _wipe(cell: WipingCell, ticks: int) -> np.ndarray:
    """Into contact, then ±0.12 m at 0.5 Hz along x; per tick [qpos, qvel, ctrl, F/T wrench]."""
    centre = np.array([0.55, 0.0, TABLE_Z - 6.0 * (1.0 / 3000.0 + 1.0 / 2000.0)])
    cell.move_to(centre + np.array([0.0, 0.0, 0.01]), 0.4)
    cell.move_to(centre, 0.3)
    d = cell.data
    out = []
    for k in range(ticks):
        t = (k + 1) * cell.task_dt
        cell.set_target(centre + np.array([0.12 * math.sin(math.pi * t), 0.0, 0.0]))
        cell.step_task()
        out.append(np.concatenate([d.qpos, d.qvel, d.ctrl, cell.sensor.wrench_site]))
    return np.array(out)


def test_the_extension_is_built_and_used_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    """The package's install builds the extension (CI too), and a default cell runs its
    physics steps through it."""
    monkeypatch.delenv(physics_loop.ENV, raising=False)
    from wiping.cell import _physics_loop  # noqa: F401  (fails if it was not built)

    cell = WipingCell(CellConfig())
    assert physics_loop.why_not(cell.impedance, cell.sensor, cell.substeps) is None
    assert isinstance(cell._loop, physics_loop.PhysicsLoop)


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
    """1.7 s of ticks (the last second wiping in contact): the state, torques and F/T estimate
    of every tick agree between the two loops to rounding (the products' terms are summed in
    another order, Λ is inverted by another elimination)."""
    a = _wipe(_cell(monkeypatch, "python", sensor, **control), 250)
    b = _wipe(_cell(monkeypatch, "compiled", sensor, **control), 250)
    scale = np.maximum(np.abs(a).max(axis=0), 1e-3)
    assert (np.abs(b - a) / scale).max() < 1e-10
    assert np.abs(a[:, -6:-3]).max() > 3.0  # in contact: the wrench is not trivially equal


def test_the_order_of_the_handed_over_buffers_is_the_c_codes() -> None:
    from wiping.cell import _physics_loop

    assert physics_loop.layout() == _physics_loop.LAYOUT
    assert len(physics_loop.ADDRESSES) == _physics_loop.N_ADDRESSES
    assert len(physics_loop.SIZES) == _physics_loop.N_SIZES
    assert len(physics_loop.SCALARS) == _physics_loop.N_SCALARS
    with pytest.raises(ValueError, match=r"^addresses must be a tuple of \d+ items$"):
        _physics_loop.Loop((1, 2), (), (), RuntimeError, ())
    with pytest.raises(RuntimeError, match=r"^the loop was not initialised$"):
        _physics_loop.Loop.__new__(_physics_loop.Loop).run(0, False)


def test_a_build_of_another_c_file_or_a_buffer_it_cannot_take_is_not_used(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``auto`` falls back to the Python loop, ``compiled`` says why: an extension whose layout
    is not this module's (a stale build), a buffer the loop refuses."""
    from types import SimpleNamespace

    from wiping.cell import _physics_loop

    with monkeypatch.context() as m:
        m.setattr(physics_loop, "_physics_loop", SimpleNamespace(LAYOUT="old", Loop=None))
        assert _cell(monkeypatch, "auto")._loop is None
        with pytest.raises(ConfigError) as err:
            _cell(monkeypatch, "compiled")
        assert str(err.value) == (
            "the compiled physics loop cannot be used: the built extension is of another "
            "_physics_loop.c (rebuild: pip install -e .)"
        )
    assert physics_loop._physics_loop is _physics_loop

    def refuse(self: physics_loop.PhysicsLoop) -> None:
        raise ValueError("rows must be a C-contiguous float64 array of shape (4, 23)")

    monkeypatch.setattr(physics_loop.PhysicsLoop, "_bind", refuse)
    assert _cell(monkeypatch, "auto")._loop is None
    with pytest.raises(ConfigError) as err:
        _cell(monkeypatch, "compiled")
    assert str(err.value) == (
        "the compiled physics loop cannot be used: rows must be a C-contiguous float64 array of "
        "shape (4, 23)"
    )


@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_a_python_callbacks_exception_comes_through_as_itself(
    monkeypatch: pytest.MonkeyPatch, loop: str
) -> None:
    """An exception raised in a MuJoCo callback (here ``mjcb_passive``) during a physics step
    reaches the caller as that exception in both loops, as through the bindings."""
    cell = _cell(monkeypatch, loop)
    cell.step_task()

    def passive(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        raise KeyError("from the callback")

    mujoco.set_mjcb_passive(passive)
    try:
        with pytest.raises(KeyError, match="from the callback"):
            cell.step_task()
    finally:
        mujoco.set_mjcb_passive(None)


def test_a_mujoco_error_outside_the_loop_still_ends_the_process(tmp_path: Path) -> None:
    """Once the loop's handler is in place, an error of MuJoCo's outside it (here mju_error
    called directly) prints MuJoCo's message and exits, as MuJoCo does without a handler."""
    script = (
        "import ctypes\n"
        "from wiping.cell import CellConfig, WipingCell\n"
        "from wiping.cell.physics_loop import _mujoco_library\n"
        "WipingCell(CellConfig(), physics_loop='compiled').step_task()\n"
        "_mujoco_library().mju_error(b'outside the loop')\n"
        "print('not reached')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 1
    assert "MuJoCo error: outside the loop" in done.stderr
    assert "not reached" not in done.stdout


@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_the_stability_check_stops_both_loops_alike(
    monkeypatch: pytest.MonkeyPatch, loop: str
) -> None:
    """The compiled loop's pre-check hands over to the cell's check, which words the reason: a
    force over the safety limit, at the same tick in both (a MuJoCo warning:
    tests/test_cell.py)."""
    monkeypatch.setenv(physics_loop.ENV, loop)
    cell = WipingCell(CellConfig(safety_limit_n=20.0))
    target = np.array([0.55, 0.0, TABLE_Z - 0.035])  # far too deep
    with pytest.raises(DivergenceError) as exc:
        cell.move_to(target, 2.0)
    assert exc.value.reason == "measured contact force 20.1 N exceeds the safety limit of 20 N"
    assert cell.data.time == pytest.approx(1.236, abs=1e-9)  # the same tick in both


def test_the_pseudoinverse_projector_runs_the_python_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    assert _cell(monkeypatch, "auto", projector="pseudoinverse")._loop is None
    with pytest.raises(ConfigError) as err:
        _cell(monkeypatch, "compiled", projector="pseudoinverse")
    assert str(err.value) == (
        'the compiled physics loop cannot be used: the projector is "pseudoinverse" (the loop '
        'implements the "dynamic" one)'
    )


def test_the_exact_law_and_the_python_choice_use_the_python_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``torque_law = "exact"`` has no linearised rows to hand over; ``python`` is asked for."""
    assert _cell(monkeypatch, "python")._loop is None
    exact = _cell(monkeypatch, "auto", torque_law="exact")
    exact.step_task()
    assert np.isfinite(exact.data.qpos).all()


def test_a_reallocation_of_the_buffers_rebinds_the_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    """A linearisation for another number of steps reallocates the impedance's rows, a resize the
    sensor's buffers; the next tick binds the C loop to the new ones and gives the Python loop's
    numbers, the F/T estimate included (which a loop on the old buffers gets wrong)."""
    ticks = []
    for loop in ("python", "compiled"):
        cell = _cell(monkeypatch, loop)
        cell.step_task()
        cell.impedance.linearize(2)
        cell.sensor.resize(8)
        for _ in range(5):
            cell.step_task()
        ticks.append(np.concatenate([cell.data.qpos, cell.data.ctrl, cell.sensor.wrench_site]))
    assert cell._loop is not None
    assert cell._loop._buffers[0] is cell.impedance._rows
    assert cell._loop._buffers[1] is cell.sensor._rec
    np.testing.assert_allclose(ticks[1], ticks[0], rtol=0.0, atol=1e-12)


def test_the_argument_overrides_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(physics_loop.ENV, "python")
    assert isinstance(WipingCell(CellConfig(), physics_loop="auto")._loop, physics_loop.PhysicsLoop)
    monkeypatch.setenv(physics_loop.ENV, "compiled")
    assert WipingCell(CellConfig(), physics_loop="python")._loop is None


def test_bad_choices_are_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(physics_loop.ENV, "fast")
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


def test_compiled_without_the_extension(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the extension ``auto`` runs the Python loop and ``compiled`` says why it cannot."""
    monkeypatch.setattr(physics_loop, "_physics_loop", None)
    assert _cell(monkeypatch, "auto")._loop is None
    with pytest.raises(ConfigError) as err:
        _cell(monkeypatch, "compiled")
    assert str(err.value) == (
        "the compiled physics loop cannot be used: the extension wiping.cell._physics_loop "
        "is not built (reinstall the package)"
    )


def test_a_mujoco_error_in_a_step_is_raised_and_the_handler_restored(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A cell whose model has a 2 kB arena: the first contact overflows MuJoCo's stack in a
    physics step inside the compiled loop, which raises MuJoCo's message as mujoco.FatalError
    (as the bindings do, and the Python loop does); the bindings raise their own as before."""
    import traceback

    from wiping.cell import cell as cell_module
    from wiping.scene import builder

    def small_arena(params: SceneParams, timestep_s: float, *, visual: bool) -> mujoco.MjModel:
        spec = builder.build_spec(params, timestep_s)
        spec.memory = 2048
        return spec.compile()

    monkeypatch.setattr(cell_module, "build_model", small_arena)
    messages = []
    for loop in ("compiled", "python"):
        cell = _cell(monkeypatch, loop)
        with pytest.raises(mujoco.FatalError) as err:
            _wipe(cell, 10)
        messages.append(str(err.value))
        if loop == "compiled":  # raised inside the C loop, not by a step of the bindings
            assert traceback.extract_tb(err.tb)[-1].name == "run"
    assert messages[0].startswith("mj_stackAlloc: out of memory")
    assert messages[0] == messages[1]
    with pytest.raises(mujoco.FatalError, match=r"^mj_stackAlloc: out of memory"):
        mujoco.mj_step(cell.model, cell.data)  # the bindings' own handling, untouched
