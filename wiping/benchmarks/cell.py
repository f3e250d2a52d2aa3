"""Benchmark of the wiping cell: bare ``mj_step`` against one physics step of the full closed loop.

``run()`` (used by ``wiping bench``) builds the default cell (iiwa 14, or ``run(robot=...)``; flat
table, 1 kHz physics, 250 Hz task layer; without the geoms that only show, as ``wiping run``
builds it: :class:`~wiping.cell.WipingCell`'s ``visual``), presses the pad on the table at about
6 N and wipes ±0.12 m at 0.5 Hz. Then, in alternating chunks so that both see the same machine load:

* ``loop_us``: wall time of :meth:`~wiping.cell.WipingCell.step_task` (IK + 4 × (``mj_step1``,
  impedance, ``mj_step2``, F/T sample) + sensor processing + stability check) plus the target
  computation, divided by the physics steps: one 1 ms physics step of the closed loop with the task
  layer amortised;
* ``mj_step_us``: bare ``mj_step`` from the same wiping states, in contact: the state is saved
  with ``mj_getState`` and restored (untimed) before every burst of 50 steps, with the closed
  loop's last torques held (``bare_in_contact_fraction``: bursts that end in contact);

* ``loop_python_us``: ``loop_us`` of a second cell, wiping the same stroke at the same times,
  whose physics steps run in the Python loop instead of the compiled one
  (:mod:`wiping.cell.physics_loop`); ``compiled_loop_speedup`` is its ratio to ``loop_us``
  (the breakdown below runs on the first cell only, so the two cells' states drift apart a
  little; both wipe the same stroke in contact);

each the minimum over the chunks (the least disturbed measurement). Also reported:
``realtime_factor = 1000 µs / loop_us``, ``loop_over_mj_step`` (target ≤ 3), and a breakdown
measured on the same states (µs per call of the Python methods, the compiled loop's reference):
``impedance_us`` (one physics step of the torque law in
use, :meth:`~wiping.control.impedance.CartesianImpedance.compute_linearized` by default),
``impedance_exact_us`` (one :meth:`~wiping.control.impedance.CartesianImpedance.compute`, the
exact law), ``linearize_us`` (one
:meth:`~wiping.control.impedance.CartesianImpedance.linearize`, once per tick), ``dynamics_us``
(one :meth:`~wiping.control.impedance.CartesianImpedance.update_dynamics`, every
``dynamics_every`` ticks), ``ik_us`` (one :meth:`~wiping.control.ik.TaskIK.step`, once per
tick), ``ik_amortized_us`` (``ik_us`` per physics step), ``setpoint_us`` (the tick's setpoint and
impedance reference: :meth:`~wiping.control.setpoint.SetpointPair.advance` and
:meth:`~wiping.control.reference.ImpedanceReference.set_tick`), ``sensor_us`` (recording one
sample plus processing one tick's block, per physics step); ``ik_exact_fraction`` is the share of
the timed ticks whose IK solved again with mink's own residuals.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from wiping.cell import CellConfig, WipingCell
from wiping.scene.builder import SceneParams

STROKE_M = 0.12
PERIOD_S = 2.0
FORCE_N = 6.0


def _wiping_cell(
    robot: str = "iiwa14", physics_loop: str | None = None
) -> tuple[WipingCell, np.ndarray]:
    config = CellConfig(scene=SceneParams(robot=robot))
    cell = WipingCell(config, physics_loop=physics_loop, visual=False)  # as runs build it
    params = cell.config.scene
    k_z = cell.config.control.stiffness_n_per_m[2]
    centre = np.array(params.work_point, dtype=float)
    centre[2] -= FORCE_N * (1.0 / params.tool.normal_stiffness_n_per_m + 1.0 / k_z)
    return cell, centre


def _target(centre: np.ndarray, t: float, out: np.ndarray) -> np.ndarray:
    out[:] = centre
    out[0] += STROKE_M * math.sin(2.0 * math.pi * t / PERIOD_S)
    return out


def _approach(cell: WipingCell, centre: np.ndarray, seconds: float) -> None:
    start = cell.tool_tip_pos()
    ticks = round(seconds / cell.task_dt)
    for i in range(ticks):
        s = min(1.0, i / (0.7 * ticks))
        s = s * s * (3.0 - 2.0 * s)
        cell.set_target(start + s * (centre - start))
        cell.step_task()


def _time_loop(cell: WipingCell, centre: np.ndarray, ticks: int, t0: float) -> float:
    tgt = np.zeros(3)
    dt = cell.task_dt
    start = time.perf_counter()
    for i in range(ticks):
        cell.set_target(_target(centre, t0 + (i + 1) * dt, tgt))
        cell.step_task()
    return (time.perf_counter() - start) / (ticks * cell.substeps) * 1e6


def _time_bare(
    model: mujoco.MjModel, data: mujoco.MjData, state: np.ndarray, steps: int, burst: int
) -> tuple[float, float]:
    """Bare ``mj_step`` from ``state`` in bursts of ``burst`` steps (restored before each burst,
    untimed), µs per step; and the fraction of bursts that ended in contact."""
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    step = mujoco.mj_step
    elapsed = 0.0
    bursts = max(steps // burst, 1)
    in_contact = 0
    for _ in range(bursts):
        mujoco.mj_setState(model, data, state, spec)
        start = time.perf_counter()
        for _ in range(burst):
            step(model, data)
        elapsed += time.perf_counter() - start
        in_contact += int(data.ncon > 0)
    return elapsed / (bursts * burst) * 1e6, in_contact / bursts


def _time_call(fn: object, calls: int) -> float:
    f = fn  # bound method, no arguments
    start = time.perf_counter()
    for _ in range(calls):
        f()  # type: ignore[operator]
    return (time.perf_counter() - start) / calls * 1e6


def run(
    chunks: int = 15, chunk_ticks: int = 125, burst: int = 50, robot: str = "iiwa14"
) -> dict[str, float]:
    """Measure the figures described in the module docstring (about 10 s of wall time) on the
    cell of ``robot``."""
    cell, centre = _wiping_cell(robot)
    py_cell, _ = _wiping_cell(robot, physics_loop="python")
    m, d = cell.model, cell.data
    t = 0.0
    # One period of wiping before measuring (steady state, warm caches).
    ticks_period = round(PERIOD_S / cell.task_dt)
    for c in (cell, py_cell):
        _approach(c, centre, 1.5)
        _time_loop(c, centre, ticks_period, t)
    t += ticks_period * cell.task_dt
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.zeros(mujoco.mj_stateSize(m, spec))
    scratch = mujoco.MjData(m)
    loop, bare, loop_py = [], [], []
    parts: dict[str, list[float]] = {}
    contact: list[float] = []
    exact0 = cell.ik.exact_solves
    for _ in range(chunks):
        loop.append(_time_loop(cell, centre, chunk_ticks, t))
        loop_py.append(_time_loop(py_cell, centre, chunk_ticks, t))
        t += chunk_ticks * cell.task_dt
        mujoco.mj_getState(m, d, state, spec)
        # Bare mj_step from the same state (on a scratch MjData: the cell's data stays untouched).
        us, frac = _time_bare(m, scratch, state, chunk_ticks * cell.substeps, burst)
        bare.append(us)
        contact.append(frac)
        for name, us in _breakdown(cell, centre, t).items():
            parts.setdefault(name, []).append(us)
        mujoco.mj_setState(m, d, state, spec)
        mujoco.mj_forward(m, d)
    ticks = chunks * chunk_ticks
    loop_us = float(min(loop))
    mj_step_us = float(min(bare))
    out = {
        "mj_step_us": mj_step_us,
        "loop_us": loop_us,
        "realtime_factor": 1000.0 / loop_us,
        "loop_over_mj_step": loop_us / mj_step_us,
        "loop_python_us": float(min(loop_py)),
        "compiled_loop_speedup": float(min(loop_py)) / loop_us,
    }
    out.update({name: float(min(v)) for name, v in parts.items()})
    out["ik_amortized_us"] = out["ik_us"] / cell.substeps
    out["ik_exact_fraction"] = (cell.ik.exact_solves - exact0) / ticks
    out["bare_in_contact_fraction"] = float(np.mean(contact))
    return out


def _breakdown(cell: WipingCell, centre: np.ndarray, t: float) -> dict[str, float]:
    """The per-call costs of the module docstring on the cell's current state (after
    ``mj_forward``, as after ``mj_step1``); the caller restores the state afterwards."""
    m, d, imp, sensor, n = cell.model, cell.data, cell.impedance, cell.sensor, cell.substeps
    mujoco.mj_forward(m, d)
    imp.linearize(n)

    def linearized() -> None:
        imp.rewind()  # one call of the tick, again
        imp.compute_linearized()

    law = linearized if cell.config.control.torque_law == "linearized" else imp.compute
    pair = cell.setpoints

    def setpoint() -> None:
        pair.advance(None)
        imp.reference.set_tick(pair, n, True)

    return {
        "impedance_us": _time_call(law, 2000),
        "impedance_exact_us": _time_call(imp.compute, 2000),
        "linearize_us": _time_call(lambda: imp.linearize(n), 1000),
        "dynamics_us": _time_call(imp.update_dynamics, 500),
        "setpoint_us": _time_call(setpoint, 1000),
        "sensor_us": _time_call(lambda: sensor.record(0), 2000)
        + _time_call(lambda: sensor.process(n), 500) / n,
        "ik_us": _time_ik(cell, centre, t, 200),
    }


def _time_ik(cell: WipingCell, centre: np.ndarray, t: float, calls: int) -> float:
    """One IK step (the cell's, :meth:`~wiping.control.ik.TaskIK.step`) along the stroke from
    the cell's reference configuration, which is restored afterwards, µs."""
    ik = cell.ik
    data = ik.cfg.data
    q_saved, qd_saved = np.array(data.qpos), np.array(data.qvel)
    exact = ik.exact_solves
    tgt = np.zeros(3)
    dt = cell.task_dt
    start = time.perf_counter()
    for i in range(calls):
        ik.step(_target(centre, t + (i + 1) * dt, tgt), None, dt)
    elapsed = (time.perf_counter() - start) / calls * 1e6
    ik.reset(q_saved[: ik.n])
    data.qvel[:] = qd_saved
    ik.exact_solves = exact
    return elapsed


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run(), indent=2, sort_keys=True))
