"""A peer to measure against: robosuite's Wipe task, stepped headless, its real-time factor.

robosuite (1.5.x) needs ``mujoco < 3.4``, which this package does not run on, so this script is
not part of the package: run it in its own virtual environment, in the same shell session and on
the same machine as ``wiping bench --only runner``, and compare the two real-time factors as a
ratio::

    python3 -m venv /tmp/rs && /tmp/rs/bin/pip install robosuite==1.5.2 "mujoco<3.4"
    /tmp/rs/bin/python benchmarks/robosuite_wipe.py        # robosuite's Wipe, real-time factor
    wiping bench --only runner                              # ours: runner_realtime_factor
    /tmp/rs/bin/python benchmarks/robosuite_wipe.py        # again, to bracket the load

The task: the IIWA arm with robosuite's default ("BASIC", operational-space) controller at 20 Hz
control and its default 500 Hz physics, no rendering, no camera observations; the action is a small
sinusoidal sweep so that the arm moves and touches the table. The first ``--warmup`` steps are not
timed (robosuite compiles its controller with numba on first use, which makes the first run about
twice as slow). The figure is the simulated time of the timed steps over their wall time, the best
of ``--repeats`` batches (the least disturbed one on a shared machine); printed as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import time


def _make_env(control_hz: float):  # type: ignore[no-untyped-def]
    import robosuite
    from robosuite.controllers import load_composite_controller_config

    config = load_composite_controller_config(controller="BASIC", robot="IIWA")
    return robosuite.make(
        "Wipe",
        robots="IIWA",
        controller_configs=config,
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        control_freq=control_hz,
        horizon=100_000,
        ignore_done=True,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400, help="timed control steps per batch")
    ap.add_argument("--repeats", type=int, default=3, help="timed batches (the best is kept)")
    ap.add_argument("--warmup", type=int, default=200, help="untimed control steps first")
    ap.add_argument("--control-hz", type=float, default=20.0)
    args = ap.parse_args()

    env = _make_env(args.control_hz)
    env.reset()
    dim = env.action_dim
    k = 0

    def step() -> None:
        nonlocal k
        action = [0.0] * dim
        action[1] = 0.1 * math.sin(k / 10.0)  # a slow lateral sweep
        env.step(action)
        k += 1

    for _ in range(args.warmup):
        step()
    best = math.inf
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for _ in range(args.steps):
            step()
        best = min(best, time.perf_counter() - t0)
    sim_s = args.steps / args.control_hz
    print(
        json.dumps(
            {
                "peer": "robosuite Wipe (IIWA, BASIC controller)",
                "control_hz": args.control_hz,
                "physics_timestep_s": float(env.sim.model.opt.timestep),
                "simulated_s_per_batch": sim_s,
                "wall_s_best_batch": best,
                "realtime_factor": sim_s / best,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
