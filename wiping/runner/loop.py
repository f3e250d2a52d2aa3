"""One task tick of a run, in the order the data flows::

    tutor acts ─► sensors ─► Observation ─► laws ─► DMP update ─► DMP step ─► target ─► cell
    push,        F/T, pose,               (10)–(19)   (6)–(9)        (1)–(5)             IK,
    markers,     camera                                                                  impedance,
    hand                                                                                 physics

The markers gesture coaching sees are the tutor's own positions (``coaching.perception =
"oracle"``) or what the camera's tracker reports (``"camera"``, :mod:`wiping.perception`: a frame
every 1/30 s, 33 ms old, held while a marker is hidden, NaN once dropped).

During the online demonstration the laws are replaced by the demonstrated reference (x, y learn
it through eqs. (6)–(9)) and the target's x, y are the demonstration's. While the person leads the
tool in adaptation (:mod:`wiping.person.tempo`) the laws act as always, but the target's x, y are
the
person's hand. In both cases the DMP's phase source is fed the tool's x, normalised to
u = (x − x_c) / A (x_c the work point, A = ``task.stroke_m``): an adaptive frequency oscillator
adapts Ω and φ to it, a constant phase ignores it; otherwise the phase runs free.

Periods are counted by the wraps of the DMP's phase (:meth:`ClosedLoop.period`), not by ticks, so
that they follow a varying Ω; with a constant Ω a period is exactly ``ticks_per_period`` ticks.
:class:`ClosedLoop` holds the buffers of one run and records every tick into a
:class:`~wiping.runner.result.Series`.

With the tempo governor (``control.speed_governor``, :mod:`wiping.control.governor`) each tick
first asks it for the scale s of the phase rate — from the DMP's path per radian of phase, the
frame site's Jacobian and the joints' measured speed — then executes the tick at s Ω: the laws see
the rate s Ω (``Observation.omega``), the DMP learns and steps with ``rate=s``, and the target's
velocity is the executed one. s = 1 while the demonstration or the person sets the pace.

With an estimated normal (``orientation.normal = "estimated"``) the sensors also update the normal
estimate, which becomes the force laws' direction; the tilt laws add the tilt DOFs' references
to the same DMP update, and the target is eq. (25c) (or (25)) of :mod:`wiping.runner.surface_frame`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from wiping.adaptation.base import LawStep, Observation
from wiping.cell import WipingCell
from wiping.control.governor import MIN_SCALE, TempoGovernor, required_ratio
from wiping.dmp.phase import AdaptiveFrequencyOscillator
from wiping.errors import DivergenceError
from wiping.runner.assembly import Parts
from wiping.runner.result import PATCH_SERIES, Series
from wiping.scene.builder import HAND_OFFSET_M

TWO_PI = 2.0 * math.pi
Motion = tuple[np.ndarray, np.ndarray]
"""A position and a velocity (the demonstration's or the leading hand's), each shape (3,)."""

OnTick = Callable[[WipingCell, float], None]
"""Called after every recorded tick with the cell and the run time; must not change the cell."""


class ClosedLoop:
    """The recorded ticks of one run (demonstration and adaptation); see the module docstring."""

    def __init__(self, parts: Parts, on_tick: OnTick | None = None) -> None:
        self.parts = parts
        self.on_tick = on_tick
        self.dt = parts.cell.task_dt
        self.tick_index = 0
        """Ticks done; the run clock is ``tick_index · dt``."""
        self.series = series = Series(parts.n_ticks)
        n = parts.dmp.n_dofs
        self.y_ref, self.yd_ref, self.ydd_ref = np.zeros(n), np.zeros(n), np.zeros(n)
        self.error, self.coupling = np.zeros(n), np.zeros(n)
        # the tick's push, target and DMP output are the recorded row's own entries
        self.push = series.field("push_force")
        self.target, self.target_vel = series.field("target"), series.field("target_vel")
        self.obs = Observation(0.0, self.dt, 0.0, parts.omega, np.zeros(3), 0.0, np.zeros(3))
        self.true_markers: np.ndarray | None = None
        """The tutor's marker positions at this tick (what the camera should see)."""
        self._signal = self._err_force = 0.0
        self._err_coach = np.zeros(n)
        """This tick's coaching error per DOF (x: ``coach_error``, y: ``coach_error_y``)."""
        self.dmp_pos = series.field("dmp_pos")
        self._normal_est, self._normal_dmp = series.field("normal_est"), series.field("normal_dmp")
        self._scalars = tuple(
            series.column(k)
            for k in (
                "t", "phase", "force_ref", "signal", "error", "coach_error", "coach_error_y",
                "omega", "omega_true", "joint_speed_ratio", "torque_saturated",
                "phase_rate_scale",
            )
        )  # fmt: skip
        self._markers_col = (series.column("markers_seen"), series.column("marker_dist"))
        self._patch_cols = tuple(series.column(k) for k in PATCH_SERIES)
        self.patch_forces: list[np.ndarray] = []
        """With the flat pad, each recorded tick's element forces (``patch_forces``)."""
        self._tool_pos = series.field("tool_pos")  # this tick's tool tip (marker_dist)
        self._per_step = 1.0 / parts.cell.substeps
        self._marker_row = False
        self._coupled = False
        """Whether a law gave a non-zero coupling term this tick."""
        self._coaching = len(parts.laws) > 1
        self.target_offset = 0.0
        """A displacement of every tick's target along the force direction
        (:attr:`Observation.direction <wiping.adaptation.base.Observation.direction>`), m; 0 in a
        run, set by a caller that corrects the target (the Gym environment's ``"offset"`` action,
        :mod:`wiping.envs`). Its change over the tick, divided by dt, is added to the target
        velocity (as the cell's own finite difference of a moving target would be)."""
        self._offset_before = 0.0
        self._omega = parts.omega
        surface, task = parts.scenario.surface, parts.scenario.task
        self._u_center, self._u_scale = surface.work_x_m, 1.0 / task.stroke_m
        self._first_period = 1 - task.demo_periods if parts.demo_ticks else 1
        self._turn_base: int | None = None
        self._period = -(2**62)
        self.period_start_tick = 0
        """The tick at which the current period began."""
        self._src = parts.dmp.phase_source
        self._init_pace(parts)

    def _init_pace(self, parts: Parts) -> None:
        """The tempo governor, its buffers and the stall limit."""
        src = self._src
        slowest = src.omega
        if isinstance(src, AdaptiveFrequencyOscillator):
            slowest = src.params.omega_min
        ctl = parts.cell.config.control
        self.governor = TempoGovernor(ctl.governor) if ctl.speed_governor else None
        """The tempo governor (``control.speed_governor``), or ``None``."""
        if self.governor is not None:
            slowest *= MIN_SCALE
        self.max_period_ticks = 2 * math.ceil(TWO_PI / (slowest * self.dt))
        """A period that lasts longer (twice the slowest the phase source allows, at the
        governor's slowest scale) has stalled."""
        self.rate = 1.0
        """s, the share of Ω the phase is executed at in the current tick (the governor's)."""
        self._xi = np.zeros(6)
        self._inv_qd_max = parts.cell.workspace["qd_max_inv"]  # 1 / q̇max, the monitor's
        self._yd = np.zeros(parts.dmp.n_dofs)

    @property
    def t(self) -> float:
        """The run clock at the current tick, s."""
        return self.tick_index * self.dt

    def period(self) -> int:
        """The DMP period of the current tick: ≤ 0 in the demonstration, from 1 in adaptation.

        A period is one turn of the DMP's phase: with Φ its unwrapped phase, the turns are
        ⌊(Φ + Ω dt / 2) / 2π⌋ (a phase within half a tick of a wrap counts as wrapped, so the
        rounding of Φ never moves a tick to the neighbouring period), numbered so that the first
        recorded tick is in the first demonstration period (or period 1 without one). The count
        never goes back (an oscillator's phase may step back across a wrap).
        """
        src = self._src  # the DMP's phase source: its Φ and Ω without the DMP's properties
        turns = math.floor((src.phase_unwrapped + 0.5 * src.omega * self.dt) / TWO_PI)
        if self._turn_base is None:
            self._turn_base = turns - self._first_period
        k = turns - self._turn_base
        if k > self._period:
            self._period = k
            self.period_start_tick = self.tick_index
        return self._period

    def check_stall(self) -> None:
        """Raise :class:`~wiping.errors.DivergenceError` when the current period has lasted more
        than :attr:`max_period_ticks` (the phase has stopped advancing)."""
        if self.tick_index - self.period_start_tick > self.max_period_ticks:
            raise DivergenceError(
                f"the DMP's phase stalled: period {self._period} lasted more than "
                f"{self.max_period_ticks * self.dt:g} s"
            )

    # -- one tick --------------------------------------------------------------------------

    def tick(self, in_demo: bool) -> None:
        """One task tick of the demonstration (``in_demo``) or of adaptation."""
        dmp, src = self.parts.dmp, self._src
        period, phase = self.period(), src.phase  # the DMP's φ and Ω are its phase source's
        self._omega = src.omega
        self.dmp_pos[...] = dmp.y[:3]
        free = not in_demo and not self.parts.person.leads(period)
        self.govern(phase, free)
        obs = self._sense(period, phase)
        if in_demo:
            hand: Motion | None = self._learn_demonstration()
        else:
            self._learn_from_laws(obs)
            hand = self._lead(period)
        # the phase source's input while the person moves the tool: its x, normalised
        signal = None if hand is None else (obs.tool_pos[0] - self._u_center) * self._u_scale
        self._act(hand, signal)
        self._record(period, phase)

    def _sense(self, period: int, phase: float) -> Observation:
        """The tutor acts on the cell (markers, push), then the sensors are read."""
        p, obs = self.parts, self.obs
        cell, tutor = p.cell, p.tutor
        if tutor.markers is not None:
            mk = tutor.markers.positions(period)
            cell.set_marker(0, mk[0])
            cell.set_marker(1, mk[1])
            cell.set_hand(tutor.markers.hand_position(period, HAND_OFFSET_M))
            obs.markers = mk
            self.true_markers = mk
        if tutor.pushes:  # otherwise leave xfrc_applied alone (a viewer may push)
            tutor.push_force(period, phase, self._omega, self.push)
            cell.apply_tool_force(self.push)
        obs.t, obs.phase, obs.omega = self.t, phase, self._omega * self.rate
        obs.force = cell.measured_force_world()
        obs.force_ref = p.scenario.force.reference(phase)
        obs.tool_pos = cell.tool_tip_pos()  # also brings the kinematics up to date
        if p.perception is not None:
            obs.markers = p.perception.step(self.t, cell.data)
        if p.frame is not None:
            p.frame.sense(cell, obs)
        return obs

    def _learn_demonstration(self) -> Motion:
        """x, y learn the demonstrated reference; returns its position and velocity."""
        pos, vel, acc = self.parts.demo.sample(self.t)
        self.y_ref[:2], self.yd_ref[:2], self.ydd_ref[:2] = pos[:2], vel[:2], acc[:2]
        self.coupling[:] = 0.0
        self._coupled = False
        self._signal = self._err_force = 0.0
        self._err_coach[:] = 0.0
        self.parts.dmp.update(self.y_ref, self.yd_ref, self.ydd_ref, self.error)
        return pos, vel

    def _learn_from_laws(self, obs: Observation) -> None:
        """Every law answers the observation; the DMP applies all answers in one update."""
        self.coupling[...] = 0.0
        self._coupled = False
        if self._coaching:  # only a coaching law writes it
            self._err_coach[:] = 0.0
        for i, law in enumerate(self.parts.laws):
            st = law.step(obs)
            self._put(law.dof, st)
            if i == 0:  # the force law
                self._signal, self._err_force = st.signal, st.error
            else:
                self._err_coach[law.dof] = st.error
        for law in self.parts.tilt_laws:
            self._put(law.dof, law.step(obs))
        self.parts.dmp.update(self.y_ref, self.yd_ref, self.ydd_ref, self.error, self.rate)

    def govern(self, phase: float, free: bool = True) -> float:
        """The governor's scale s for this tick (1 without one, or while the demonstration or
        the person sets the pace, ``free`` false): ξ = d(task)/dφ of the DMP's state (z = dy/dφ,
        through eq. (25c) or (25) with a surface frame) and the frame site's Jacobian give the
        required ratio of eq. (G1) at the DMP's Ω when the phase enters a new bin of the
        governor's table, and the last tick's fastest physics step (eq. (G4)) the measured one,
        stored at ``phase`` in either case; also kept as :attr:`rate`."""
        g = self.governor
        if g is None:
            return 1.0
        cell, ratio = self.parts.cell, None
        if g.due(phase):
            dmp, xi = self.parts.dmp, self._xi
            frame = self.parts.frame
            if frame is None:
                xi[:3] = dmp.z[:3]
            else:
                frame.phase_velocity(dmp.y, dmp.z, xi)
            ratio = required_ratio(cell.frame_jacobian(), xi, self._src.omega, self._inv_qd_max)
        g.observe(phase, ratio, cell.tick_speed_ratio(), self.rate)
        self.rate = g.scale(phase) if free else 1.0
        return self.rate

    def _lead(self, period: int) -> Motion | None:
        """The person's hand while they lead the tool in this period, else ``None``."""
        person = self.parts.person
        if not person.leads(period):
            return None
        pos, vel, _ = person.hand(self.t, self.parts.dmp.phase_unwrapped)
        return pos, vel

    def _put(self, dof: int, st: LawStep) -> None:
        """A law's answer into the DMP update: a reference to learn, or an external error."""
        self.coupling[dof] = st.coupling
        if st.coupling:
            self._coupled = True
        if st.reference is not None:
            self.y_ref[dof], self.yd_ref[dof], self.ydd_ref[dof] = st.reference
        else:
            self.error[dof] = st.error

    def _act(self, hand: Motion | None, signal: float | None) -> None:
        """The DMP steps (its phase source with the input ``signal``); its output (x, y from the
        demonstration or the leading hand while the person moves the tool), moved by
        :attr:`target_offset` along the force direction (and its velocity by the offset's rate),
        is the cell's target for the next tick."""
        dmp, cell = self.parts.dmp, self.parts.cell
        # without a coupling term the DMP steps without one (the same numbers, fewer operations)
        s = self.rate
        dmp.step(self.dt, self.coupling if self._coupled else None, signal, s)
        yd = dmp.yd if s == 1.0 else np.multiply(dmp.yd, s, out=self._yd)  # the executed ẏ
        quat = None
        if self.parts.frame is None:
            self.target[...] = dmp.y
            self.target_vel[...] = yd
        else:
            quat = self.parts.frame.target(dmp.y, yd, self.target, self.target_vel)
        if hand is not None:
            self.target[:2], self.target_vel[:2] = hand[0][:2], hand[1][:2]
        offset, before = self.target_offset, self._offset_before
        if offset or before:
            direction = self.obs.direction
            self.target += offset * direction
            self.target_vel += ((offset - before) / self.dt) * direction
            self._offset_before = offset
        cell.set_target(self.target, self.target_vel, quat)
        cell.step_task()

    def _record(self, period: int, phase: float) -> None:
        """The tick's row of the series: the cell's state, the loop's values (the push, target
        and DMP output are written in place as the tick runs), one store. ``joint_speed_ratio``
        is the largest over the tick's physics steps (:meth:`WipingCell.tick_speed_ratio`): the
        state at the tick's end alone would miss a peak between two ticks;
        ``torque_saturated`` the fraction of its steps with a torque saturated."""
        s, cell, obs = self.series, self.parts.cell, self.obs
        row = s.row
        cell.state_into(s.state)
        t = self.t
        c_t, c_phase, c_fref, c_sig, c_err, c_cx, c_cy, c_om, c_omt, c_js, c_sat, c_s = (
            self._scalars
        )
        row[c_t] = t
        row[c_phase] = phase
        row[c_fref] = obs.force_ref
        row[c_sig] = self._signal
        row[c_err] = self._err_force
        row[c_cx] = self._err_coach.item(0)
        row[c_cy] = self._err_coach.item(1)
        row[c_om] = self._omega
        row[c_omt] = self.parts.person.omega_true(t)
        row[c_js] = cell.tick_speed_ratio()
        row[c_sat] = cell.tick_saturated_steps() * self._per_step
        row[c_s] = self.rate
        self._normal_est[...] = obs.direction
        frame = self.parts.frame
        self._normal_dmp[...] = obs.direction if frame is None else frame.learned_normal
        if obs.markers is not None or self.true_markers is not None or self._marker_row:
            self._record_markers(row)
        if self.parts.patch is not None:
            self._record_patch(row)
        s.commit(period)
        self.tick_index += 1
        if period >= 1 and self.period() > period:  # the phase wrapped: period ended
            dmp = self.parts.dmp
            s.snapshot(period, dmp.weights, dmp.P)
        if self.on_tick is not None:
            self.on_tick(cell, self.t - self.dt)

    def _record_patch(self, row: np.ndarray) -> None:
        """The flat pad's contact after the tick's last physics step (:data:`PATCH_SERIES`)."""
        patch, frame = self.parts.patch, self.parts.frame
        assert patch is not None
        patch.update()
        self.patch_forces.append(patch.forces.copy())
        c_area, c_x, c_y, c_mask, c_sx, c_sy, c_yaw = self._patch_cols
        row[c_area], row[c_mask], row[c_yaw] = patch.fraction, patch.mask, patch.yaw()
        row[c_x], row[c_y] = patch.cop.item(0), patch.cop.item(1)
        if frame is not None:
            row[c_sx], row[c_sy] = frame.cop_sensed.item(0), frame.cop_sensed.item(1)

    def _record_markers(self, row: np.ndarray) -> None:
        """``markers_seen`` and ``marker_dist`` of the row (0 at a tick without markers)."""
        seen, dist = self._markers_col
        obs = self.obs
        self._marker_row = True
        row[seen] = 0.0 if obs.markers is None else float(np.isfinite(obs.markers[:2]).all())
        if self.true_markers is None:
            row[dist] = 0.0
        else:
            row[dist] = float(np.min(np.linalg.norm(self.true_markers - self._tool_pos, axis=1)))
