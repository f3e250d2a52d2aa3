"""Benchmark of the periodic DMP's hot path: ``dmp_step_us`` (issue 3).

One iteration is what the runner does every control tick while learning: one
:meth:`~wiping.dmp.PeriodicDMP.learn_from_reference` (eqs. (6)–(9)) plus one
:meth:`~wiping.dmp.PeriodicDMP.step` (eqs. (1)–(5)), 3 DOFs × 25 kernels, 500 Hz, T = 2 s.
``dmp_adapt_step_us`` is the same with :meth:`~wiping.dmp.PeriodicDMP.update_from_error`.

``dmp_step_5dof_us`` is the DMP of surface-normal following: x, y and the normal offset plus the
two tilt DOFs (``orientation.normal = "estimated"``), one :meth:`~wiping.dmp.PeriodicDMP.update`
(the normal DOF adapted by an external error, the two tilt DOFs learning their references, x and
y repeating: the runner's tick) plus one step; ``dmp_step_3dof_update_us`` is the same tick of
the 3-DOF DMP (z adapted, x and y repeating), and ``dmp_5dof_over_3dof`` their ratio (target
≤ 1.6; of the fastest batches, see :func:`_tick`). The 5-DOF tick updates learning and adapted
DOFs in one pass (:meth:`~wiping.dmp.rls.KernelRLS.mixed`); as two passes it cost 1.9 ×.

When the optional ``bench`` extra is installed, the same run times the ``step`` of
movement_primitives' (discrete) ``DMP`` and of pydmps' ``DMPs_rhythmic`` with 3 DOFs and 25
basis functions (neither learns online) and reports the ratios ``<theirs> / ours``. If a
package is missing, its keys are omitted and ``<name>_missing`` is set to 1.0.

Every figure is the median over ``repeats`` batches of ``batch`` iterations, after a warm-up;
``dmp_step_us_min`` is the fastest batch (the figure least disturbed by other processes).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from wiping.dmp import DMPParams, PeriodicDMP

N_DOFS = 3
N_KERNELS = 25
DT = 0.002
PERIOD = 2.0


def _times_us(fn: Callable[[], object], batch: int, repeats: int, warmup: int) -> np.ndarray:
    for _ in range(warmup):
        fn()
    times = np.empty(repeats)
    clock = time.perf_counter_ns
    for i in range(repeats):
        t0 = clock()
        for _ in range(batch):
            fn()
        times[i] = (clock() - t0) / batch / 1000.0
    return times


def _median_us(fn: Callable[[], object], batch: int, repeats: int, warmup: int) -> float:
    return float(np.median(_times_us(fn, batch, repeats, warmup)))


def _ours(batch: int, repeats: int, warmup: int) -> dict[str, float]:
    omega = 2.0 * math.pi / PERIOD
    params = DMPParams(n_kernels=N_KERNELS)
    dmp = PeriodicDMP(params, goal=np.zeros(N_DOFS), omega=omega)
    y_ref = np.array([0.12, 0.05, 0.01])
    yd_ref = np.array([0.3, -0.1, 0.02])
    ydd_ref = np.array([-1.0, 0.4, 0.1])
    learn, step = dmp.learn_from_reference, dmp.step

    def learn_step() -> None:
        learn(y_ref, yd_ref, ydd_ref)
        step(DT)

    times = _times_us(learn_step, batch, repeats, warmup)
    out = {"dmp_step_us": float(np.median(times)), "dmp_step_us_min": float(times.min())}

    adapt = PeriodicDMP(params, goal=np.zeros(N_DOFS), omega=omega)
    adapt.set_mode(range(N_DOFS), "adapt")
    err = np.array([0.01, -0.02, 0.03])
    update, astep = adapt.update_from_error, adapt.step

    def adapt_step() -> None:
        update(err)
        astep(DT)

    out["dmp_adapt_step_us"] = _median_us(adapt_step, batch, repeats, warmup)
    out.update(_tick(batch, repeats, warmup))
    return out


def _tick(batch: int, repeats: int, warmup: int) -> dict[str, float]:
    """The runner's tick with and without the two tilt DOFs (module docstring), timed in
    alternating batches so that both see the same load. The ratio is that of the fastest
    batches (the least disturbed by other processes, as ``dmp_step_us_min``): on a loaded
    machine a longer batch is more often interrupted, which inflates a ratio of medians."""
    omega = 2.0 * math.pi / PERIOD
    params = DMPParams(n_kernels=N_KERNELS)
    ticks = []
    for n in (3, 5):
        dmp = PeriodicDMP(params, goal=np.zeros(n), omega=omega)
        dmp.set_mode([0, 1], "repeat")
        dmp.set_mode(2, "adapt")
        if n == 5:
            dmp.set_mode([3, 4], "learn")
        refs = (
            np.array([0.12, 0.05, 0.01, 0.2, -0.1][:n]),
            np.array([0.3, -0.1, 0.02, 0.3, 0.1][:n]),
            np.array([-1.0, 0.4, 0.1, -0.5, 0.2][:n]),
            np.array([0.0, 0.0, 0.03, 0.0, 0.0][:n]),
        )

        def tick(
            dmp: PeriodicDMP = dmp,
            refs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] = refs,
        ) -> None:
            dmp.update(*refs)
            dmp.step(DT)

        ticks.append(tick)
    times = np.empty((2, repeats))
    for i in range(repeats):
        for j, fn in enumerate(ticks):
            times[j, i] = _times_us(fn, batch, 1, warmup if i == 0 else 0)[0]
    return {
        "dmp_step_3dof_update_us": float(np.median(times[0])),
        "dmp_step_5dof_us": float(np.median(times[1])),
        "dmp_step_3dof_update_us_min": float(times[0].min()),
        "dmp_step_5dof_us_min": float(times[1].min()),
        "dmp_5dof_over_3dof": float(times[1].min() / times[0].min()),
    }


def _movement_primitives(batch: int, repeats: int, warmup: int) -> float | None:
    try:
        from movement_primitives.dmp import DMP
    except ImportError:
        return None
    t = np.arange(0.0, PERIOD + DT / 2, DT)
    y = np.stack([0.12 * np.sin(math.pi * t), 0.05 * np.sin(2 * math.pi * t), 0.01 * t], axis=1)
    dmp = DMP(n_dims=N_DOFS, execution_time=PERIOD, dt=DT, n_weights_per_dim=N_KERNELS)
    dmp.imitate(t, y)
    dmp.configure(start_y=y[0], goal_y=y[-1])
    state = {"y": y[0].copy(), "yd": np.zeros(N_DOFS), "n": 0}
    n_steps = len(t) - 1

    def step() -> None:
        if state["n"] >= n_steps:  # keep the phase inside the movement
            dmp.reset()
            state["y"], state["yd"], state["n"] = y[0].copy(), np.zeros(N_DOFS), 0
        state["y"], state["yd"] = dmp.step(state["y"], state["yd"])
        state["n"] += 1

    return _median_us(step, batch, repeats, warmup)


def _pydmps(batch: int, repeats: int, warmup: int) -> float | None:
    try:
        from pydmps.dmp_rhythmic import DMPs_rhythmic
    except ImportError:
        return None
    n = int(PERIOD / DT)
    s = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    path = np.stack([0.12 * np.sin(s), 0.05 * np.sin(2 * s), 0.01 * np.cos(s)])
    dmp = DMPs_rhythmic(n_dmps=N_DOFS, n_bfs=N_KERNELS, dt=DT)
    dmp.imitate_path(y_des=path)
    dmp.reset_state()
    return _median_us(lambda: dmp.step(tau=1.0), batch, repeats, warmup)


def run(batch: int = 200, repeats: int = 50, warmup: int = 2000) -> dict[str, float]:
    """Time the DMP hot path (and the optional reference libraries); µs per call."""
    out = _ours(batch, repeats, warmup)
    ours = out["dmp_step_us"]
    for name, fn in (("movement_primitives", _movement_primitives), ("pydmps", _pydmps)):
        us = fn(batch, repeats, warmup)
        if us is None:
            out[f"{name}_missing"] = 1.0
        else:
            out[f"{name}_step_us"] = us
            out[f"{name}_over_dmp_step"] = us / ours
    return out


if __name__ == "__main__":  # pragma: no cover
    for key, value in run().items():
        print(f"{key:32s} {value:10.3f}")
