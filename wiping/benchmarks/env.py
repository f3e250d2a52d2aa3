"""Benchmark of the Gym environment: one env step against one runner tick.

``run()`` (used by ``wiping bench``) makes ``wiping/Wiping-v0`` through ``gymnasium.make`` (with
its wrappers, as a user gets it) on ``tilted_compare`` with the Diff law kept, ``"offset"``
actions of 0 and ``decimation = 1``, so that a step does a runner tick's work plus the env's own
(checking the action, the observation, the reward, the info). Then, on the same episode and in
alternating chunks of :data:`CHUNK` ticks so that both see the same machine load and the same
states:

* ``env_runner_tick_us``: a tick as :func:`~wiping.runner.stages.adapt` runs it
  (:func:`~wiping.runner.stages.adaptation_done`, :func:`~wiping.runner.stages.tick`, inside
  :func:`~wiping.runner.numeric_errors_raised`);
* ``env_step_us``: one ``env.step(action)``;

each the median over the chunks. Also reported: ``env_steps_per_s``, ``env_step_over_runner_tick``
(target ≤ 1.25), ``env_realtime_factor`` (simulated over wall time) and ``env_reset_s`` (one
``reset``: building the cell, the settle stage and the warm-up, the best of two).

Needs the optional extra ``rl`` (Gymnasium).
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from wiping.errors import WipingError

CHUNK = 50
"""Ticks per timed chunk."""
CHUNKS = 30
"""Chunks of each kind (alternating)."""


def _env() -> Any:
    try:
        import gymnasium

        import wiping.envs
    except ImportError as exc:
        raise WipingError(
            "the env benchmark needs the optional extra 'rl': pip install -e '.[rl]'"
        ) from exc
    periods = (2 * CHUNKS * CHUNK) // 500 + 2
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
    loop = base._loop
    action = np.zeros(1, dtype=np.float32)
    ticks, steps = [], []
    for _ in range(CHUNKS):
        t0 = time.perf_counter()
        with numeric_errors_raised():
            for _ in range(CHUNK):
                if adaptation_done(loop):
                    break
                tick(loop)
        t1 = time.perf_counter()
        for _ in range(CHUNK):
            env.step(action)
        t2 = time.perf_counter()
        ticks.append((t1 - t0) / CHUNK)
        steps.append((t2 - t1) / CHUNK)
    env.close()
    tick_s, step_s = statistics.median(ticks), statistics.median(steps)
    return {
        "env_step_us": step_s * 1e6,
        "env_runner_tick_us": tick_s * 1e6,
        "env_step_over_runner_tick": step_s / tick_s,
        "env_steps_per_s": 1.0 / step_s,
        "env_realtime_factor": base.dt / step_s,
        "env_reset_s": min(resets),
    }
