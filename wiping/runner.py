"""Run a scenario: the closed loop from sensor to DMP weights to target to torque.

Data flow of one task tick (``task_hz``, default 250 Hz), in this order::

    cell sensors ──► Observation ──► laws (z: force law; x: coaching) ──► DMP update
    (F/T, pose)                      eqs. (10)–(19)                      eqs. (6)–(9)
        ▲                                                                    │
        │                                                                    ▼
    physics + impedance (1 kHz) ◄── IK (mink) ◄── target y, ẏ ◄── DMP step, eqs. (1)–(5)

A run has three stages: *settle* (the arm moves from ``home`` to the start pose:
above the table, or in contact at the depth that gives about F0; with a batch-fitted
DMP it then wipes one warm-up period with no law active; not recorded),
*demonstration* (``task.demo_periods`` periods; with ``demo = "online"`` the robot
follows the demonstration while the x/y DMP learns it through eqs. (6)–(9); with
``"batch"`` the DMP is fitted beforehand and the demonstration periods are skipped),
and *adaptation* (periods 1..``task.periods``: the robot follows the DMP, whose z DOF is
adapted by the scenario's force law and whose x DOF is coached when the scenario has a
tutor). Periods are counted in DMP phase.

A run that goes unstable stops, is marked ``diverged`` with the reason, and keeps the
data recorded until then.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wiping import metrics
from wiping.adaptation.base import AdaptationLaw, Observation
from wiping.adaptation.diff import Diff
from wiping.adaptation.direct import Direct
from wiping.adaptation.velocity_resolved import VelocityResolved
from wiping.cell import CellConfig, WipingCell
from wiping.coaching.force import ForceCoaching
from wiping.coaching.gesture import GestureCoaching
from wiping.control.impedance import ImpedanceParams
from wiping.control.sensor import SensorParams
from wiping.demonstration import Demonstration
from wiping.dmp import DMPParams, PeriodicDMP
from wiping.errors import DivergenceError
from wiping.scenario import Scenario
from wiping.scene.builder import SceneParams
from wiping.scene.surface import SurfaceParams, surface_height
from wiping.tutor import MarkerHold, Tutor

SETTLE_S = 1.5
"""Duration of the settle stage (s): ramp to the start pose, then hold."""
CONTACT_PENETRATION_M = 0.0005
"""Steady penetration of the pad into the table with the default ``solimp`` (≈ 0.5 mm)."""


def cell_config(scenario: Scenario) -> CellConfig:
    """The cell of a scenario: robot, table, tool, sensor and controller settings."""
    sf, tool, ctl, sen = scenario.surface, scenario.tool, scenario.control, scenario.sensor
    scene = SceneParams(
        robot=scenario.robot,
        surface=SurfaceParams(
            kind=sf.kind,
            tilt_deg=sf.tilt_deg if sf.kind == "tilted" else 0.0,
            amplitude_m=sf.amplitude_m,
            wavelength_m=sf.wavelength_m,
            work_x_m=scenario.task.center_x_m,
        ),
        k_env_n_per_m=tool.k_env_n_per_m,
        sponge_damping_n_s_per_m=tool.damping_n_s_per_m,
        friction_mu=tool.friction,
        markers=scenario.coaching.mode == "gesture",
    )
    rot = ctl.rot_stiffness_nm_per_rad
    return CellConfig(
        scene=scene,
        impedance=ImpedanceParams(
            stiffness_pos=ctl.stiffness_n_per_m,
            stiffness_rot=(rot, rot, rot),
            damping_ratio=ctl.damping_ratio,
        ),
        sensor=SensorParams(
            noise_std_force=sen.noise_std_n,
            bias_force=(0.0, 0.0, sen.bias_n),
            cutoff_hz=sen.filter_hz,
        ),
        physics_hz=ctl.physics_hz,
        task_hz=ctl.task_hz,
        force_limit_n=scenario.force.safety_limit_n,
        seed=scenario.seed,
    )


def start_height(scenario: Scenario, surface_z: float) -> float:
    """Tool-tip target height at the start: above the surface, or pressing with about F0.

    In contact the target lies below the surface by F0 (1/k_env + 1/K_z) (the sponge and
    the impedance's z spring in series) plus the pad's steady contact penetration.
    """
    task = scenario.task
    if task.start == "above":
        return surface_z + task.start_height_m
    kz = scenario.control.stiffness_n_per_m[2]
    depth = scenario.force.reference(0.0) * (1.0 / scenario.tool.k_env_n_per_m + 1.0 / kz)
    return surface_z - depth - CONTACT_PENETRATION_M


def make_demonstration(scenario: Scenario) -> Demonstration:
    """The demonstrated stroke of a scenario."""
    task = scenario.task
    return Demonstration(
        period_s=task.period_s,
        stroke_m=task.stroke_m,
        center=(task.center_x_m, 0.0),
        variability=task.variability,
        seed=scenario.seed,
    )


def make_dmp(scenario: Scenario, demo: Demonstration, goal: np.ndarray, dt: float) -> PeriodicDMP:
    """The 3-DOF (x, y, z) DMP at ``goal``, ready for the demonstration stage.

    With ``task.demo = "batch"`` x and y are fitted to ``task.demo_periods`` periods of the
    demonstration (sampled at ``dt``), z to a constant at ``goal[2]``, and every DOF repeats;
    with ``"online"`` x and y are in learning mode (the runner feeds the demonstration).
    """
    task, d = scenario.task, scenario.dmp
    params = DMPParams(
        n_kernels=d.n_kernels,
        alpha_z=d.alpha_z,
        beta_z=d.beta_z,
        forgetting=d.forgetting,
        p_min=d.p_min,
        p_max=d.p_max,
    )
    dmp = PeriodicDMP(params, goal=goal, omega=demo.omega, y0=goal.copy())
    if task.demo == "batch":
        periods = max(task.demo_periods, 1)
        t_fit = np.arange(periods * round(task.period_s / dt)) * dt
        pos, _, _ = demo.sample(t_fit)
        pos[:, 2] = goal[2]
        dmp.fit_batch(t_fit, pos, n_periods=periods)
        dmp.set_mode([0, 1, 2], "repeat")
    else:
        dmp.set_mode([0, 1], "learn")
        dmp.set_mode([2], "repeat")
    return dmp


def make_force_law(scenario: Scenario, method: str) -> AdaptationLaw:
    """The z-DOF law of ``method`` with the scenario's gains."""
    g = scenario.gains
    if method == "velocity_resolved":
        return VelocityResolved(dof=2, kp=g.velocity_resolved.kp, kd=g.velocity_resolved.kd)
    if method == "direct":
        return Direct(dof=2, kl=g.direct.kl, kfb=g.direct.kfb)
    if method == "diff":
        return Diff(dof=2, kl=g.diff.kl, filter_hz=g.diff.filter_hz)
    raise ValueError(method)  # unreachable: Scenario validates methods


def make_coaching_law(scenario: Scenario) -> AdaptationLaw | None:
    """The x-DOF coaching law, or ``None``."""
    c, g = scenario.coaching, scenario.gains
    if c.mode == "force":
        return ForceCoaching(
            dof=0, kF=g.force_coaching.kF, dead_zone_n=g.force_coaching.dead_zone_n
        )
    if c.mode == "gesture":
        return GestureCoaching(dof=0, gain=g.gesture.gain, p_min=g.gesture.p_min)
    return None


def make_tutor(scenario: Scenario, surface_z: float) -> Tutor:
    """The simulated tutor of a scenario (marker heights relative to the surface if asked)."""
    c = scenario.coaching
    pushes = tuple(c.pushes)
    hold = None
    if c.marker is not None:
        m = c.marker
        pos = np.array(m.position, dtype=float)
        if m.relative_to_surface:
            pos[2] += surface_z
        hold = MarkerHold(
            (float(pos[0]), float(pos[1]), float(pos[2])),
            m.first_period,
            m.last_period,
            up=m.up,
            spacing_m=m.spacing_m,
        )
    return Tutor(pushes=pushes, markers=hold)


@dataclass
class RunResult:
    """One run: its time series (task rate), per-period weights and metrics.

    ``series`` holds the :data:`SERIES_3D` and :data:`SERIES_1D` arrays and ``period``, one row
    per task tick, plus per-period snapshots taken at the end of each period: ``weights`` and
    ``P`` (shape (K, n_dofs, N)) and ``weights_period`` (K,), the first (period 0) being the
    state adaptation starts from.
    """

    name: str
    method: str
    status: str = "ok"
    reason: str | None = None
    series: dict[str, np.ndarray] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    coached_periods: tuple[int, ...] = ()

    def summary(self) -> dict[str, Any]:
        """The run's entry in ``metrics.json``."""
        return {"method": self.method, "status": self.status, "reason": self.reason, **self.metrics}


SERIES_3D = (
    "tool_pos",
    "tool_vel",
    "target",
    "target_vel",
    "force_meas",
    "force_true",
    "push_force",
)
SERIES_1D = (
    "t",
    "phase",
    "force_ref",
    "signal",
    "error",
    "coach_error",
    "surface_z",
    "marker_dist",
)


class _Recorder:
    """Preallocated task-rate time series."""

    def __init__(self, n: int) -> None:
        self.n = 0
        self.data: dict[str, np.ndarray] = {k: np.zeros((n, 3)) for k in SERIES_3D}
        self.data.update({k: np.zeros(n) for k in SERIES_1D})
        self.data["period"] = np.zeros(n, dtype=np.int64)

    def trimmed(self) -> dict[str, np.ndarray]:
        return {k: v[: self.n].copy() for k, v in self.data.items()}


def _smoothstep(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def run_method(
    scenario: Scenario,
    method: str,
    *,
    name: str | None = None,
    on_tick: Callable[[WipingCell, float], None] | None = None,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Run ``scenario`` with force law ``method`` on z; see the module docstring.

    Args:
        on_tick: called after every task tick with the cell and the run time (for
            recorders and viewers); it must not change the cell.
        progress: called with the completed fraction (0..1) about 100 times per run.
    """
    task, force = scenario.task, scenario.force
    cell = WipingCell(cell_config(scenario))
    dt = cell.task_dt
    omega = 2.0 * math.pi / task.period_s
    ticks_per_period = round(task.period_s / dt)
    cx = task.center_x_m
    surf = cell.surface_params
    h0 = float(surface_height(surf, cx, 0.0))

    z0 = start_height(scenario, h0)
    demo = make_demonstration(scenario)
    d = scenario.dmp
    dmp = make_dmp(scenario, demo, np.array([cx, 0.0, z0]), dt)
    params = dmp.params
    demo_ticks = task.demo_periods * ticks_per_period if task.demo == "online" else 0

    z_law = make_force_law(scenario, method)
    coach = make_coaching_law(scenario)
    laws = [z_law] if coach is None else [z_law, coach]
    tutor = make_tutor(scenario, h0)

    n_ticks = demo_ticks + task.periods * ticks_per_period
    rec = _Recorder(n_ticks)
    result = RunResult(name=name or method, method=method, coached_periods=tutor.pushed_periods)
    if tutor.markers is not None:
        result.coached_periods = tuple(
            range(tutor.markers.first_period, tutor.markers.last_period + 1)
        )

    snapshots: list[tuple[int, np.ndarray, np.ndarray]] = []
    e_vec = np.zeros(3)
    coupling = np.zeros(3)
    y_ref = np.zeros(3)
    yd_ref = np.zeros(3)
    ydd_ref = np.zeros(3)
    push = np.zeros(3)
    target = np.zeros(3)
    target_vel = np.zeros(3)
    obs = Observation(0.0, dt, 0.0, omega, np.zeros(3), 0.0, np.zeros(3), None)
    has_markers = tutor.markers is not None

    try:
        cell.reset()
        # --- settle ----------------------------------------------------------------------
        start = cell.tool_tip_pos().copy()
        first = dmp.y.copy()
        if demo_ticks:
            first[:2] = demo.sample(0.0)[0][:2]
        settle_ticks = round(SETTLE_S / dt)
        for i in range(settle_ticks):
            s = _smoothstep(i / (0.6 * settle_ticks))
            cell.set_target(start + s * (first - start))
            cell.step_task()
        if not demo_ticks:
            # warm-up: one period along the fitted DMP, no law active, not recorded; the
            # arm and the DMP (which starts off its limit cycle) reach steady wiping first
            for _ in range(ticks_per_period):
                dmp.step(dt)
                cell.set_target(dmp.y, dmp.yd)
                cell.step_task()
        # --- demonstration and adaptation --------------------------------------------------
        started = False
        report_every = max(n_ticks // 100, 1)
        for tick in range(n_ticks):
            t = tick * dt
            period = tick // ticks_per_period - task.demo_periods * (demo_ticks > 0) + 1
            phase = dmp.phase  # wrapped to [0, 2π)
            in_demo = tick < demo_ticks
            if has_markers:
                assert tutor.markers is not None
                mk = tutor.markers.positions(period)
                cell.set_marker(0, mk[0])
                cell.set_marker(1, mk[1])
                obs.markers = mk
            if tutor.pushes:  # otherwise leave xfrc_applied alone (a viewer may push)
                tutor.push_force(period, phase, omega, push)
                cell.apply_tool_force(push)

            obs.t, obs.phase = t, phase
            obs.force = cell.measured_force_world()
            obs.force_ref = force.reference(phase)
            obs.tool_pos = cell.tool_tip_pos()

            signal = err_z = err_x = 0.0
            coupling[:] = 0.0
            if in_demo:
                p, v, a = demo.sample(t)
                y_ref[:2], yd_ref[:2], ydd_ref[:2] = p[:2], v[:2], a[:2]
                dmp.learn_from_reference(y_ref, yd_ref, ydd_ref)
            else:
                if not started:
                    dmp.set_mode([0, 1], "repeat")
                    # each adapted DOF starts learning with a fresh covariance Pi(0)
                    P = np.array(dmp.P)
                    for law in laws:
                        P[law.dof] = params.p_init
                    dmp.set_weights(np.array(dmp.weights), P)
                    snapshots.append((0, np.array(dmp.weights), np.array(dmp.P)))
                    for law in laws:
                        dmp.set_mode([law.dof], law.mode)
                        law.start(float(dmp.y[law.dof]), omega, d.alpha_z, d.beta_z)
                    started = True
                learn = adapt = False
                for law in laws:
                    st = law.step(obs)
                    coupling[law.dof] = st.coupling
                    if law.mode == "learn":
                        assert st.reference is not None
                        y_ref[law.dof], yd_ref[law.dof], ydd_ref[law.dof] = st.reference
                        learn = True
                    else:
                        e_vec[law.dof] = st.error
                        adapt = True
                    if law is z_law:
                        signal, err_z = st.signal, st.error
                    else:
                        err_x = st.error
                if learn:
                    dmp.learn_from_reference(y_ref, yd_ref, ydd_ref)
                if adapt:
                    dmp.update_from_error(e_vec)
            dmp.step(dt, coupling)
            target[:] = dmp.y
            target_vel[:] = dmp.yd
            if in_demo:
                target[:2], target_vel[:2] = p[:2], v[:2]
            cell.set_target(target, target_vel)
            cell.step_task()

            i = rec.n
            r = rec.data
            r["t"][i] = t
            r["phase"][i] = phase
            r["period"][i] = period
            r["tool_pos"][i] = cell.tool_tip_pos()
            r["tool_vel"][i] = cell.tool_tip_vel()
            r["target"][i] = target
            r["target_vel"][i] = target_vel
            r["force_meas"][i] = cell.measured_force_world()
            r["force_true"][i] = cell.true_contact_force_world()
            r["push_force"][i] = push
            r["force_ref"][i] = obs.force_ref
            r["signal"][i] = signal
            r["error"][i] = err_z
            r["coach_error"][i] = err_x
            if has_markers and obs.markers is not None:
                tp = r["tool_pos"][i]
                r["marker_dist"][i] = float(np.min(np.linalg.norm(obs.markers - tp, axis=1)))
            rec.n += 1
            if (tick + 1) % ticks_per_period == 0 and not in_demo:
                snapshots.append((period, np.array(dmp.weights), np.array(dmp.P)))
            if on_tick is not None:
                on_tick(cell, t)
            if progress is not None and tick % report_every == 0:
                progress(tick / n_ticks)
    except DivergenceError as exc:
        result.status = "diverged"
        result.reason = exc.reason
    if progress is not None:
        progress(1.0)
    result.series = rec.trimmed()
    tool = result.series["tool_pos"]
    result.series["surface_z"] = np.asarray(surface_height(surf, tool[:, 0], tool[:, 1]))
    if snapshots:
        result.series["weights_period"] = np.array([k for k, _, _ in snapshots], dtype=np.int64)
        result.series["weights"] = np.stack([w for _, w, _ in snapshots])
        result.series["P"] = np.stack([p for _, _, p in snapshots])
    result.metrics = compute_metrics(scenario, result)
    return result


def compute_metrics(scenario: Scenario, result: RunResult) -> dict[str, Any]:
    """The metrics of ``metrics.json`` for one run (see :mod:`wiping.metrics`)."""
    s = result.series
    period = s["period"]
    fz = s["force_true"][:, 2]
    rms = metrics.force_rms_per_period(period, fz, s["force_ref"])
    out: dict[str, Any] = {
        "force_rms_per_period": rms,
        "hysteresis": None,
        "contact_fraction": metrics.contact_fraction(period, fz) if period.size else 0.0,
        "periods_to_1N": metrics.periods_to(rms, 1.0),
    }
    if rms:
        last = period == period.max()
        out["hysteresis"] = metrics.hysteresis(
            s["tool_pos"][last, 0],
            s["tool_vel"][last, 0],
            fz[last],
            center=scenario.task.center_x_m,
            half_stroke=scenario.task.stroke_m,
        )
        out["mean_force_last_period"] = float(np.mean(fz[last]))
        out["force_rms_last_period"] = rms[-1]
        out["contact_fraction_last_period"] = float(np.mean(fz[last] > 0.05))
    if scenario.coaching.mode != "none" and result.coached_periods and rms:
        out.update(coaching_metrics(result))
    return out


def coaching_metrics(result: RunResult) -> dict[str, Any]:
    """Path change, its phase and locality, drift after coaching, z-force band during it."""
    s = result.series
    period, phase, x = s["period"], s["phase"], s["target"][:, 0]
    coached = result.coached_periods
    first, last_coached = coached[0], coached[-1]
    k_max = int(period.max())
    before_k = max(first - 1, 1)
    if k_max <= last_coached:  # the run ended before coaching did
        return {}
    paths = {
        k: metrics.path_by_phase(phase[period == k], x[period == k])
        for k in range(1, k_max + 1)
        if np.any(period == k)
    }
    change = metrics.path_change(paths[before_k], paths[k_max])
    after = [paths[k] for k in range(last_coached + 2, k_max + 1) if k in paths]
    drift = metrics.drift_per_period(after) if len(after) > 1 else []
    during = np.isin(period, coached)
    fz = s["force_true"][during, 2]
    return {
        "path_change_m": change.largest_m,
        "path_change_signed_m": change.largest_signed_m,
        "path_change_phase_rad": change.phase_rad,
        "path_change_share_outside": change.share_outside,
        "drift_per_period_m": max(drift) if drift else None,
        "coaching_force_z_min_n": float(fz.min()) if fz.size else None,
        "coaching_force_z_max_n": float(fz.max()) if fz.size else None,
    }
