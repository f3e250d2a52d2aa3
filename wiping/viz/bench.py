"""What Rerun recording costs a 1 kHz loop: ``python -m wiping.viz.bench [seconds] [model.xml]``.

Runs ``seconds`` of simulated time (1 kHz) of a loop with and without a
:class:`~wiping.viz.recorder.RerunRecorder` in ``save`` mode, used as the run's tap uses it: a
display frame (poses of every moving body and the force arrow) whenever
:meth:`~wiping.viz.recorder.RerunRecorder.frame_due` says so (30 Hz), six series kept every
step in a NumPy array (in both loops, as the runner keeps them anyway) and sent whole at the
end. It reports the CPU time per step of both loops and the recording's share:

- ``bare``: ``mj_step`` alone (a lower bound of any closed loop: the recorder's relative cost
  is largest there);
- ``tick``: ``mj_step`` plus an impedance-like Python tick (3×nv site Jacobian, task-space
  inertia through ``mj_solveM``, a PD force, ``τ = Jᵀ Λ F + bias − d q̇``), roughly the
  controller part of the real loop (which also runs IK, the DMP and the sensor filter, so costs
  more).

The model defaults to a 12-body chain of capsules built here (no dependency on the scene); pass
any model with at least one site (the last site is the "tool"). Repeats interleave the variants
and keep the minimum of each, to damp the noise of a shared machine.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from wiping.errors import ConfigError
from wiping.viz.recorder import RerunRecorder
from wiping.viz.sink import RerunParams


def chain_model(n_bodies: int = 12, timestep: float = 1e-3) -> mujoco.MjModel:
    """A stand-in scene: a chain of hinged capsule links on a floor.

    Args:
        n_bodies: Bodies counting the world (``n_bodies - 1`` links).
        timestep: Physics time step [s].

    Returns:
        The model: torque motors on every joint and a site ``tip`` on the last link.
    """
    links = n_bodies - 1
    body = '<site name="tip" pos="0 0 0.1"/>'
    for i in range(links, 0, -1):
        axis = "1 0 0" if i % 2 else "0 1 0"
        body = (
            f'<body name="link{i}" pos="0 0 0.1"><joint name="j{i}" axis="{axis}" damping="0.5"/>'
            f'<geom type="capsule" size="0.03 0.05" pos="0 0 0.05"/>{body}</body>'
        )
    motors = "".join(f'<motor joint="j{i}"/>' for i in range(1, links + 1))
    return mujoco.MjModel.from_xml_string(
        f'<mujoco><option timestep="{timestep}"/><worldbody>'
        f'<geom type="plane" size="1 1 0.1"/>{body}</worldbody>'
        f"<actuator>{motors}</actuator></mujoco>"
    )


class _ImpedanceTick:
    """A stand-in controller tick with preallocated buffers: translational impedance at a site,
    ``F = Λ (K e − D ẋ)`` with ``Λ = (J M⁻¹ Jᵀ)⁻¹``, ``τ = Jᵀ F + bias − d q̇``."""

    def __init__(self, model: mujoco.MjModel, site: int) -> None:
        nv = model.nv
        self.model, self.site = model, site
        self.J = np.zeros((3, nv))
        self.MinvJ = np.zeros((3, nv))
        self.force = np.zeros(3)
        self.target = np.zeros(3)
        self.home = np.zeros(3)
        self.started = False

    def __call__(self, data: mujoco.MjData) -> None:
        m, J = self.model, self.J
        if not self.started:
            self.home[:] = data.site_xpos[self.site]
            self.started = True
        mujoco.mj_jacSite(m, data, J, None, self.site)
        mujoco.mj_solveM(m, data, self.MinvJ, J)
        lam = np.linalg.inv(J @ self.MinvJ.T + 1e-4 * np.eye(3))
        self.target[:] = self.home
        self.target[0] += 0.05 * np.sin(2.0 * np.pi * 0.5 * data.time)
        self.force[:] = 400.0 * (self.target - data.site_xpos[self.site]) - 40.0 * (J @ data.qvel)
        tau = J.T @ (lam @ self.force) + data.qfrc_bias - 0.5 * data.qvel
        data.ctrl[:] = tau[: m.nu]


def _loop(
    model: mujoco.MjModel, steps: int, record: bool, tick: bool, out_dir: Path
) -> tuple[float, float, int]:
    """Run ``steps`` steps.

    Args:
        model: The model (its last site is the tool).
        steps: Physics steps.
        record: Record with a :class:`RerunRecorder` (else the same loop without it).
        tick: Run the stand-in controller every step.
        out_dir: Where the ``.rrd`` goes.

    Returns:
        Wall time [s], process CPU time [s] and the ``.rrd``'s size [bytes] (0 unrecorded).
    """
    data = mujoco.MjData(model)
    if model.nkey > 0:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    site = model.nsite - 1
    controller = _ImpedanceTick(model, site) if tick else None
    path = out_dir / f"bench_{int(tick)}.rrd"
    rec = None
    if record:
        rec = RerunRecorder(
            model, RerunParams(mode="save", path=path), application_id="wiping_bench"
        )
    times = np.zeros(steps)
    series = np.zeros((steps, 6))
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps):
        if controller is not None:
            controller(data)
        mujoco.mj_step(model, data)
        t = data.time
        tip = data.site_xpos[site]
        times[k] = t
        series[k] = (data.qvel[0], 10.0, data.qvel[1], data.qpos[0], tip[2], 0.0)
        if rec is not None and rec.frame_due(t):
            rec.record_frame(t, data, tip, tip)
    if rec is not None:
        rec.record_series(
            times,
            force_measured=series[:, 0],
            force_reference=series[:, 1],
            force_true=series[:, 2],
            error=series[:, 3],
            tool_height=series[:, 4],
            tutor_force=series[:, 5],
        )
        rec.close()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu, path.stat().st_size if record else 0


def run(
    seconds: float = 60.0, model: mujoco.MjModel | None = None, repeats: int = 3
) -> dict[str, float]:
    """Measure the recorder's cost (see the module docstring) per variant ``bare`` and ``tick``.

    Args:
        seconds: Simulated time per loop [s].
        model: The model (default :func:`chain_model`); it needs a site.
        repeats: Loops per variant and recording state; each figure is the minimum.

    Returns:
        Per variant, keys ``viz_<variant>_``: ``step_us`` / ``rec_step_us`` (process CPU µs per
        step without / with recording, all threads of this process: the recorder's background
        threads count, other processes on a shared machine do not), ``rec_cost_frac`` (relative
        extra CPU), ``rec_cost_frac_wall`` (the same in wall time, noisier) and
        ``rrd_mb_per_sim_min``.

    Raises:
        ConfigError: The model has no site.
    """
    model = chain_model() if model is None else model
    if model.nsite == 0:
        raise ConfigError("model must have at least one site (the tool), got none")
    steps = round(seconds / model.opt.timestep)
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for variant, tick in (("bare", False), ("tick", True)):
            base: list[tuple[float, float, int]] = []
            rec: list[tuple[float, float, int]] = []
            for _ in range(repeats):
                base.append(_loop(model, steps, False, tick, Path(tmp)))
                rec.append(_loop(model, steps, True, tick, Path(tmp)))
            bw, bc = min(x[0] for x in base), min(x[1] for x in base)
            rw, rc = min(x[0] for x in rec), min(x[1] for x in rec)
            out[f"viz_{variant}_step_us"] = 1e6 * bc / steps
            out[f"viz_{variant}_rec_step_us"] = 1e6 * rc / steps
            out[f"viz_{variant}_rec_cost_frac"] = (rc - bc) / bc
            out[f"viz_{variant}_rec_cost_frac_wall"] = (rw - bw) / bw
            mb_per_min = rec[-1][2] / 1e6 * 60.0 / (steps * model.opt.timestep)
            out[f"viz_{variant}_rrd_mb_per_sim_min"] = mb_per_min
    return out


def main(argv: list[str] | None = None) -> None:
    """``python -m wiping.viz.bench [seconds] [model.xml]``: print :func:`run`'s figures.

    Args:
        argv: The arguments (default ``sys.argv[1:]``).
    """
    args = sys.argv[1:] if argv is None else argv
    seconds = float(args[0]) if args else 60.0
    model = mujoco.MjModel.from_xml_path(args[1]) if len(args) > 1 else None
    for key, value in run(seconds, model).items():
        print(f"{key:36s} {value:10.3f}")


if __name__ == "__main__":
    main()
