"""Benchmark of the Gym environment: one env step against one runner tick.

``run()`` (used by ``wiping bench``) makes ``wiping/Wiping-v0`` through ``gymnasium.make`` (with
its wrappers, as a user gets it) on ``tilted_compare`` with the Diff law kept, ``"offset"``
actions of 0 and ``decimation = 1``, so that a step does a runner tick's work plus the env's own
(checking the action, the observation, the reward, the info). Then, on the same episode and in
alternating chunks of :data:`CHUNK` ticks (A B, B A, ...) so that both see the same machine load
and the same states:

* ``env_runner_tick_us``: a tick as :func:`~wiping.runner.stages.adapt` runs it
  (:func:`~wiping.runner.stages.adaptation_done`, :func:`~wiping.runner.stages.tick`, inside
  :func:`~wiping.runner.numeric_errors_raised`);
* ``env_step_us``: one ``env.step(action)``;

each the minimum over the chunks (the least disturbed measurement, as in
:mod:`~wiping.benchmarks.cell`; medians on the shared 2-core machine swing by ±20 %). Also
reported: ``env_overhead_us`` (the difference), ``env_steps_per_s``,
``env_step_over_runner_tick`` (target ≤ 1.25), ``env_realtime_factor`` (simulated over wall time)
and ``env_reset_s`` (one ``reset``: building the cell, the settle stage and the warm-up, the best
of two).

Needs the optional extra ``rl`` (Gymnasium).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from wiping.errors import WipingError

CHUNK = 25
"""Ticks per timed chunk."""
CHUNKS = 60
"""Chunks of each kind (alternating)."""


def _env() -> Any:
    try:
        import gymnasium

        import wiping.envs
    except ImportError as exc:
        raise WipingError(
            "the env benchmark needs the optional extra 'rl': pip install -e '.[rl]'"
        ) from exc
    periods = (2 * CHUNKS * CHUNK) // 500 + 2  # every chunk inside adaptation
    return gymnasium.make(
        wiping.envs.ENV_ID,
        scenario="tilted_compare",
        sets=[f"task.periods={periods}"],
        method="diff",
        action_mode="offset",
    )


def run() -> dict[str, float]:
    """Figures of the module docstring."""
    from wiping.runner import numeric_errors_raised
    from wiping.runner.stages import adaptation_done, tick

    env = _env()
    resets = []
    for _ in range(2):
        t0 = time.perf_counter()
        env.reset(seed=0)
        resets.append(time.perf_counter() - t0)
    base = env.unwrapped
    loop = base.loop
    action = np.zeros(1, dtype=np.float32)

    def runner_chunk() -> float:
        t0 = time.perf_counter()
        with numeric_errors_raised():
            for _ in range(CHUNK):
                if adaptation_done(loop):
                    break
                tick(loop)
        return (time.perf_counter() - t0) / CHUNK

    def env_chunk() -> float:
        t0 = time.perf_counter()
        for _ in range(CHUNK):
            env.step(action)
        return (time.perf_counter() - t0) / CHUNK

    ticks, steps = [], []
    for i in range(CHUNKS):  # in the order A B, B A, A B, ...: a drift in load cancels
        if i % 2:
            steps.append(env_chunk())
            ticks.append(runner_chunk())
        else:
            ticks.append(runner_chunk())
            steps.append(env_chunk())
    env.close()
    tick_s, step_s = min(ticks), min(steps)
    return {
        "env_step_us": step_s * 1e6,
        "env_runner_tick_us": tick_s * 1e6,
        "env_overhead_us": (step_s - tick_s) * 1e6,
        "env_step_over_runner_tick": step_s / tick_s,
        "env_steps_per_s": 1.0 / step_s,
        "env_realtime_factor": base.dt / step_s,
        "env_reset_s": min(resets),
    }
