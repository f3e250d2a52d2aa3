"""One task tick of a run, in the order the data flows::

    tutor acts ─► sensors ─► Observation ─► laws ─► DMP update ─► DMP step ─► target ─► cell
    push,        F/T, pose,               (10)–(19)   (6)–(9)        (1)–(5)             IK,
    markers,     camera                                                                  impedance,
    hand                                                                                 physics

The markers gesture coaching sees are the tutor's own positions (``coaching.perception =
"oracle"``) or what the camera's tracker reports (``"camera"``, :mod:`wiping.perception`: a frame
every 1/30 s, 33 ms old, held while a marker is hidden, NaN once dropped).

During the online demonstration the laws are replaced by the demonstrated reference (x, y learn
it through eqs. (6)–(9)) and the target's x, y are the demonstration's. :class:`ClosedLoop` holds
the buffers of one run and records every tick into a :class:`~wiping.runner.result.Series`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from wiping.adaptation.base import LawStep, Observation
from wiping.cell import WipingCell
from wiping.runner.assembly import Parts
from wiping.runner.result import Series
from wiping.scene.builder import HAND_OFFSET_M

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
        self.series = Series(parts.n_ticks)
        n = parts.dmp.n_dofs
        self.y_ref, self.yd_ref, self.ydd_ref = np.zeros(n), np.zeros(n), np.zeros(n)
        self.error, self.coupling = np.zeros(n), np.zeros(n)
        self.push = np.zeros(3)
        self.target, self.target_vel = np.zeros(3), np.zeros(3)
        self.obs = Observation(0.0, self.dt, 0.0, parts.omega, np.zeros(3), 0.0, np.zeros(3))
        self.true_markers: np.ndarray | None = None
        """The tutor's marker positions at this tick (what the camera should see)."""
        self._signal = self._err_force = 0.0
        self._err_coach = np.zeros(n)
        """This tick's coaching error per DOF (x: ``coach_error``, y: ``coach_error_y``)."""

    @property
    def t(self) -> float:
        """The run clock at the current tick, s."""
        return self.tick_index * self.dt

    def period(self) -> int:
        """The DMP period of the current tick: ≤ 0 in the demonstration, from 1 in adaptation."""
        p = self.parts
        demo_periods = p.scenario.task.demo_periods if p.demo_ticks else 0
        return self.tick_index // p.ticks_per_period - demo_periods + 1

    # -- one tick --------------------------------------------------------------------------

    def tick(self, in_demo: bool) -> None:
        """One task tick of the demonstration (``in_demo``) or of adaptation."""
        period, phase = self.period(), self.parts.dmp.phase
        obs = self._sense(period, phase)
        if in_demo:
            demo = self._learn_demonstration()
        else:
            self._learn_from_laws(obs)
        self._act(demo if in_demo else None)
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
            tutor.push_force(period, phase, p.omega, self.push)
            cell.apply_tool_force(self.push)
        obs.t, obs.phase = self.t, phase
        obs.force = cell.measured_force_world()
        obs.force_ref = p.scenario.force.reference(phase)
        obs.tool_pos = cell.tool_tip_pos()  # also brings the kinematics up to date
        if p.perception is not None:
            obs.markers = p.perception.step(self.t, cell.data)
        return obs

    def _learn_demonstration(self) -> tuple[np.ndarray, np.ndarray]:
        """x, y learn the demonstrated reference; returns its position and velocity."""
        pos, vel, acc = self.parts.demo.sample(self.t)
        self.y_ref[:2], self.yd_ref[:2], self.ydd_ref[:2] = pos[:2], vel[:2], acc[:2]
        self.coupling[:] = 0.0
        self._signal = self._err_force = 0.0
        self._err_coach[:] = 0.0
        self.parts.dmp.update(self.y_ref, self.yd_ref, self.ydd_ref, self.error)
        return pos, vel

    def _learn_from_laws(self, obs: Observation) -> None:
        """Every law answers the observation; the DMP applies all answers in one update."""
        self.coupling[:] = 0.0
        self._err_coach[:] = 0.0
        for i, law in enumerate(self.parts.laws):
            st = law.step(obs)
            self._put(law.dof, st)
            if i == 0:  # the force law
                self._signal, self._err_force = st.signal, st.error
            else:
                self._err_coach[law.dof] = st.error
        self.parts.dmp.update(self.y_ref, self.yd_ref, self.ydd_ref, self.error)

    def _put(self, dof: int, st: LawStep) -> None:
        """A law's answer into the DMP update: a reference to learn, or an external error."""
        self.coupling[dof] = st.coupling
        if st.reference is not None:
            self.y_ref[dof], self.yd_ref[dof], self.ydd_ref[dof] = st.reference
        else:
            self.error[dof] = st.error

    def _act(self, demo: tuple[np.ndarray, np.ndarray] | None) -> None:
        """The DMP steps; its output (x, y from the demonstration while it runs) is the cell's
        target for the next tick."""
        dmp, cell = self.parts.dmp, self.parts.cell
        dmp.step(self.dt, self.coupling)
        self.target[:] = dmp.y
        self.target_vel[:] = dmp.yd
        if demo is not None:
            self.target[:2], self.target_vel[:2] = demo[0][:2], demo[1][:2]
        cell.set_target(self.target, self.target_vel)
        cell.step_task()

    def _record(self, period: int, phase: float) -> None:
        s, cell, obs = self.series, self.parts.cell, self.obs
        i, r = s.n, s.data
        r["t"][i] = self.t
        r["phase"][i] = phase
        r["period"][i] = period
        r["tool_pos"][i] = cell.tool_tip_pos()
        r["tool_vel"][i] = cell.tool_tip_vel()
        r["target"][i] = self.target
        r["target_vel"][i] = self.target_vel
        r["force_meas"][i] = cell.measured_force_world()
        r["force_true"][i] = cell.true_contact_force_world()
        r["push_force"][i] = self.push
        r["force_ref"][i] = obs.force_ref
        r["signal"][i] = self._signal
        r["error"][i] = self._err_force
        r["coach_error"][i] = self._err_coach[0]
        r["coach_error_y"][i] = self._err_coach[1]
        if obs.markers is not None:
            r["markers_seen"][i] = float(np.isfinite(obs.markers[:2]).all())
        if self.true_markers is not None:
            r["marker_dist"][i] = float(
                np.min(np.linalg.norm(self.true_markers - r["tool_pos"][i], axis=1))
            )
        s.n += 1
        self.tick_index += 1
        if self.tick_index % self.parts.ticks_per_period == 0 and period >= 1:
            dmp = self.parts.dmp
            s.snapshot(period, dmp.weights, dmp.P)
        if self.on_tick is not None:
            self.on_tick(cell, self.t - self.dt)
