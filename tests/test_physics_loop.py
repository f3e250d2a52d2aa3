"""The compiled tick (wiping.cell.physics_loop): built from the declaration of the tick's memory
and used by default, refused when stale or handed a buffer it cannot take, MuJoCo's errors and
callbacks' exceptions raised as through the bindings. The agreement with the Python tick and the
choice between them: tests/test_loop.py."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from wiping.cell import CellConfig, WipingCell, physics_loop
from wiping.cell import loop as tick_loop
from wiping.cell.loop import PythonLoop
from wiping.control import layout
from wiping.errors import ConfigError
from wiping.scene.builder import SceneParams

from helpers import loop_cell, loop_wipe


def test_the_extension_is_built_and_used_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    """The package's install builds the extension (CI too), and a default cell runs its
    physics steps through it."""
    monkeypatch.delenv(tick_loop.ENV, raising=False)
    from wiping.cell import _physics_loop  # noqa: F401  (fails if it was not built)

    cell = WipingCell(CellConfig())
    assert physics_loop.why_not(cell.impedance, cell.sensor, cell.substeps) is None
    assert isinstance(cell.loop, physics_loop.PhysicsLoop)


def test_the_extension_was_built_from_the_declaration() -> None:
    """The built extension's enums and layout string are those the declaration generates."""
    from wiping.cell import _physics_loop

    assert layout.layout() == _physics_loop.LAYOUT
    assert len(layout.addresses()) == _physics_loop.N_ADDRESSES
    assert len(layout.SIZES) == _physics_loop.N_SIZES
    assert len(layout.SCALARS) == _physics_loop.N_SCALARS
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
        assert isinstance(loop_cell(monkeypatch, "auto").loop, PythonLoop)
        with pytest.raises(ConfigError) as err:
            loop_cell(monkeypatch, "compiled")
        assert str(err.value) == (
            "the compiled physics loop cannot be used: the built extension is of another "
            "_physics_loop.c (rebuild: pip install -e .)"
        )
    assert physics_loop._physics_loop is _physics_loop

    def refuse(buffers: object, workspace: object) -> None:
        raise ValueError("rows must be a C-contiguous float64 array of shape (4, 23)")

    monkeypatch.setattr(physics_loop, "check_buffers", refuse)
    assert isinstance(loop_cell(monkeypatch, "auto").loop, PythonLoop)
    with pytest.raises(ConfigError) as err:
        loop_cell(monkeypatch, "compiled")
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
    cell = loop_cell(monkeypatch, loop)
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


def test_compiled_without_the_extension(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the extension ``auto`` runs the Python loop and ``compiled`` says why it cannot."""
    monkeypatch.setattr(physics_loop, "_physics_loop", None)
    assert isinstance(loop_cell(monkeypatch, "auto").loop, PythonLoop)
    with pytest.raises(ConfigError) as err:
        loop_cell(monkeypatch, "compiled")
    assert str(err.value) == (
        "the compiled physics loop cannot be used: the extension wiping.cell._physics_loop "
        "is not built (reinstall the package)"
    )


def test_a_mujoco_error_in_a_step_is_raised_and_the_handler_restored(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A cell whose model has a 4 kB arena (the flat face's geoms need over 3 kB to forward without
    contact; 2 kB did for the sphere's): the first contact overflows MuJoCo's stack in a
    physics step inside the compiled loop, which raises MuJoCo's message as mujoco.FatalError
    (as the bindings do, and the Python loop does); the bindings raise their own as before."""
    import traceback

    from wiping.cell import cell as cell_module
    from wiping.scene import builder

    def small_arena(params: SceneParams, timestep_s: float, *, visual: bool) -> mujoco.MjModel:
        spec = builder.build_spec(params, timestep_s)
        spec.memory = 4096
        return spec.compile()

    monkeypatch.setattr(cell_module, "build_model", small_arena)
    messages = []
    for loop in ("compiled", "python"):
        cell = loop_cell(monkeypatch, loop)
        with pytest.raises(mujoco.FatalError) as err:
            loop_wipe(cell, 10)
        messages.append(str(err.value))
        if loop == "compiled":  # raised inside the C loop, not by a step of the bindings
            assert traceback.extract_tb(err.tb)[-1].name == "run"
    assert messages[0].startswith("mj_stackAlloc: out of memory")
    assert messages[0] == messages[1]
    with pytest.raises(mujoco.FatalError, match=r"^mj_stackAlloc: out of memory"):
        mujoco.mj_step(cell.model, cell.data)  # the bindings' own handling, untouched


@pytest.mark.parametrize(
    ("name", "bad", "message"),
    [
        ("rows", np.zeros((3, 23)), "rows must be a C-contiguous float64 array of shape"),
        ("index_law", np.zeros(21), "index_law must be of type intp, got float64"),
        ("xmat", np.zeros(18)[::2], "xmat must be a C-contiguous float64 array of shape"),
    ],
)
def test_a_buffer_not_as_declared_is_refused(name: str, bad: np.ndarray, message: str) -> None:
    """Each buffer is checked against its declaration before its address is handed over."""
    cell = WipingCell(CellConfig(), physics_loop="compiled")
    ws = cell.workspace
    buffers = {**ws.owned(), **cell.impedance.ports(), **cell.sensor.ports()}
    buffers.update(qvel=cell.data.qvel, warnings=cell.data.warning.number)
    buffers["stacked"] = cell.setpoints.stacked
    physics_loop.check_buffers(buffers, ws)  # as the loop was handed them
    with pytest.raises(ValueError, match=f"^{message}"):
        physics_loop.check_buffers({**buffers, name: bad}, ws)
