"""The wiping cell: one MuJoCo scene, its F/T sensor, Cartesian impedance and mink IK, stepped at
two rates.

One task tick (``control.task_hz``, default 250 Hz) of :meth:`WipingCell.step_task` is the control
chain, each stage handing a value to the next::

    target pose ──► IK (mink) ──► JointReference ──► Setpoint ──► impedance τ ──► physics
    (set_target)    one QP        q_ref(k+1), q̇_ref   x_ref, ω_ref,  at 1 kHz       (mj_step)
                                                       q̈_ref        ×  physics_hz / task_hz

The target given before a tick is the pose the reference reaches at the *end* of that tick (the IK
runs one tick ahead of the physics). :mod:`wiping.control.setpoint` turns the joint reference into
the impedance's setpoint (twist by finite difference, ``q̈_ref`` from the change of ``q̇_ref``).
``control.setpoint_mode``:

* ``"interpolate"`` (default): the impedance setpoint ``x_ref`` and the posture reference ``q_ref``
  move linearly from the previous setpoint to the new one over the tick;
* ``"hold"``: the new setpoint is applied at the start of the tick and held.

The orientation setpoint is the new one, held over the tick (it barely changes while wiping).
``Λ``, ``D`` and the nullspace projector are refreshed at the first physics step of every
``control.dynamics_every``-th tick (default every 4th) and held in between. What follows the IK
and the setpoint in a tick runs in a :class:`~wiping.cell.loop.TickLoop` (the Python reference or
the compiled tick), on the memory of the cell's :attr:`~WipingCell.workspace`, which the
impedance and the sensor share (:mod:`wiping.control.layout` declares it).

Stability: after every tick the cell raises :class:`~wiping.errors.DivergenceError` (with a
one-line ``reason``; the run adds the time) if MuJoCo raised any warning since
:meth:`WipingCell.reset` (bad qpos/qvel/qacc, which MuJoCo also uses for non-finite states, contact
buffer full, ...), the velocity is not finite, or the sensor's unfiltered contact force at the
tick's last sample exceeds ``safety_limit_n``. MuJoCo's own printing of its warnings (to the
console and a ``MUJOCO_LOG.TXT`` in the current folder) is replaced, once a cell is made, by a
handler that logs them at ``INFO`` level (logger ``wiping.cell``): the divergence reports them.
Then the joint-speed monitor (:mod:`wiping.cell.monitor`) raises its subclass
:class:`~wiping.errors.JointSpeedLimitError` when a joint has stayed above its rated speed for
longer than ``control.joint_speed_grace_s`` (unless ``control.joint_speed_stop`` is false).

Forces: :meth:`WipingCell.measured_force_world` (F/T estimate, filtered) and
:meth:`WipingCell.true_contact_force_world` (MuJoCo's contact sensor on the pad) are the force
the environment exerts on the tool: pressing down on a table (z up) gives a positive z
component. Positions:
:meth:`WipingCell.tool_tip_pos` is the pad bottom (moves with the sponge); targets refer to the pad
bottom at zero compression (the rigid ``tcp`` site). In a static contact the TCP sits ``F / k_env``
below the contact point (the sponge's compression) and the target ``F (1/k_env + 1/K_z)`` below it
(the sponge and the impedance's z spring in series), plus the soft contact's ≈ 0.57 mm
penetration.

No module-level state (but MuJoCo's warning handler, which is the process's): every cell owns its
model, data, sensor noise generator, IK configuration and buffers, so several cells can live in one
process.
"""

from __future__ import annotations

import logging
import math

import mujoco
import numpy as np

from wiping.cell.config import CellConfig
from wiping.cell.loop import TickLoop, make_loop
from wiping.cell.monitor import SpeedMonitor, fill_limits
from wiping.control.contact import PadContactForce
from wiping.control.gather import gather_index
from wiping.control.ik import TaskIK
from wiping.control.impedance import CartesianImpedance
from wiping.control.orientation import slerp
from wiping.control.sensor import FTSensor
from wiping.control.setpoint import SetpointPair
from wiping.control.workspace import Dims, Workspace
from wiping.errors import ConfigError, DivergenceError, ModelError
from wiping.scene import builder, tool
from wiping.scene.builder import build_model
from wiping.scene.robots import RobotSpec, get_robot
from wiping.scene.surface import SurfaceParams
from wiping.util.validation import check_positive, check_vector

_log = logging.getLogger(__name__)
_F64 = np.dtype(np.float64)


def _mujoco_warning(message: str) -> None:
    """MuJoCo's warning handler while cells exist: the log, not the console (module docstring)."""
    _log.info("MuJoCo: %s", " ".join(message.split()))


class WipingCell:
    """A simulated wiping cell (see the module docstring).

    Args:
        config: the cell.
        physics_loop: ``"auto"``, ``"compiled"`` or ``"python"``: who runs a tick's part after
            the IK and the setpoint (the impedance, the physics steps, the F/T processing;
            :mod:`wiping.cell.loop`: the same numbers to rounding); ``None``: as
            ``WIPING_PHYSICS_LOOP`` says, ``"auto"`` when unset.
        visual: keep the geoms that only show (default); ``False`` leaves them out of the model
            (:func:`~wiping.scene.builder.strip_visual`): the same physics to the bit, a fifth
            less per physics step, but nothing to render but the collision geoms.
    """

    def __init__(
        self, config: CellConfig, *, physics_loop: str | None = None, visual: bool = True
    ) -> None:
        if not isinstance(config, CellConfig):
            raise ConfigError(f"config must be a CellConfig, got {config!r}")
        mujoco.set_mju_user_warning(_mujoco_warning)
        self.config = config
        ctl = config.control
        self.robot: RobotSpec = get_robot(config.scene.robot)
        self.physics_dt = 1.0 / ctl.physics_hz
        self.task_dt = 1.0 / ctl.task_hz
        self.substeps = ctl.substeps
        self.visual = bool(visual)
        """Whether the model has the geoms that only show (the constructor's ``visual``)."""
        self.model = build_model(config.scene, timestep_s=self.physics_dt, visual=self.visual)
        self.data = mujoco.MjData(self.model)
        self.rng = np.random.default_rng(config.seed)
        self._find_elements()
        self._make_controller(physics_loop)
        self._make_views()
        self.reset()

    def _find_elements(self) -> None:
        """The model's contract elements the cell uses (ids), or a one-line ModelError."""
        m = self.model
        try:
            self._tip_id = m.site(tool.TOOL_TIP_SITE).id
            self._tcp_id = m.site(builder.TCP_SITE).id
            self._pad_id = m.geom(tool.PAD_GEOM).id
            self._sponge_body = m.body(tool.SPONGE_BODY).id
            sponge_jnt = m.joint(tool.SPONGE_JOINT).id
            self._home_key = m.key(builder.HOME_KEY).id
        except KeyError as exc:
            raise ModelError(f"scene lacks a contract element: {exc}") from exc
        self._sponge_jnt = sponge_jnt
        self._sponge_q = int(m.jnt_qposadr[sponge_jnt])
        self.k_env = float(np.ravel(m.jnt_stiffness[sponge_jnt])[0])
        self._sponge_mass = float(m.body_subtreemass[self._sponge_body])
        self._markers = []
        for name in builder.MARKER_BODIES:
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            if bid >= 0 and m.body_mocapid[bid] >= 0:
                self._markers.append(int(m.body_mocapid[bid]))
        hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, builder.HAND_BODY)
        self._hand = int(m.body_mocapid[hand]) if hand >= 0 else -1

    def _make_controller(self, physics_loop: str | None) -> None:
        """The control chain: the tick's workspace, the impedance, the IK, the F/T sensor, the
        setpoints and the tick loop (:func:`~wiping.cell.loop.make_loop`)."""
        m, d, config, robot = self.model, self.data, self.config, self.robot
        ctl = config.control
        self.workspace = Workspace(Dims(m.nu, m.nv, self.substeps, config.sensor.filter_order))
        """The memory of the cell's ticks (:mod:`wiping.control.layout`)."""
        fill_limits(self.workspace, m, robot.qd_max)
        self.speed_monitor = SpeedMonitor(
            self.workspace["watch"], robot.qd_max, self.physics_dt, ctl.joint_speed_stop,
            ctl.joint_speed_grace_s,
        )  # fmt: skip
        """The joint-speed monitor (:mod:`wiping.cell.monitor`; ``control.joint_speed_stop``)."""
        self.impedance = CartesianImpedance(
            m, d, ctl, site=builder.TCP_SITE, workspace=self.workspace
        )
        self.ik = TaskIK(m, robot.joint_names, robot.qd_max, robot.home, ctl.ik)
        self.sensor = FTSensor(
            m, d, config.sensor, self.physics_dt, self.rng, block=self.substeps,
            workspace=self.workspace,
        )  # fmt: skip
        self._interpolate = ctl.setpoint_mode == "interpolate"
        self.setpoints = SetpointPair(robot.ndof, self.task_dt)
        """The previous and the latest setpoint of the impedance (the IK's reference)."""
        self.setpoints.connect(*self.ik.reference_sources(self._tcp_id))
        self.loop: TickLoop = make_loop(
            m, d, self.impedance, self.sensor, self.setpoints, self.substeps,
            interpolate=self._interpolate, linearized=ctl.torque_law == "linearized",
            force_limit_n=config.safety_limit_n, wanted=physics_loop,
        )  # fmt: skip
        """What runs a tick after its IK and setpoint (:mod:`wiping.cell.loop`)."""

    def _make_views(self) -> None:
        """Live views of MuJoCo's data for the recording and the stability check."""
        m, d, robot = self.model, self.data, self.robot
        self._target_pos = np.zeros(3)
        self._target_quat = np.zeros(4)
        self._quat_in = np.zeros(4)
        self._target_vel = np.zeros(3)
        self._has_quat = False
        self._has_vel = False
        self._raw_force = self.sensor.raw_wrench_site[:3]
        self._warnings = d.warning.number  # live view of MuJoCo's warning counters
        self._tip_pos = d.site_xpos[self._tip_id]
        self._qvel = d.qvel
        self._arm_qvel = self._qvel[: robot.ndof]  # the arm's dofs first (the impedance checks)
        self._inv_qd_max = self.workspace["qd_max_inv"]
        self._tcp_axis = d.site_xmat[self._tcp_id][2::3]  # live views for state_into
        self._pad_pos = d.geom_xpos[self._pad_id]
        self._dyn_every = self.config.control.dynamics_every
        self._force_limit_sq = self.config.safety_limit_n**2
        self._fresh = True
        self._vel6 = np.zeros(6)
        self._jac = np.zeros((6, m.nv))
        face = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "face")  # the flat pad's, or -1
        self._true_force = PadContactForce(m, d, builder.PAD_CONTACT_SENSOR, self._pad_id, face)
        # state_into's tool_pos, tool_axis, pad_center in one gather (None: array by array)
        self._pose_gather = gather_index(d, (self._tip_pos, self._tcp_axis, self._pad_pos))

    # -- lifecycle -------------------------------------------------------------------------

    def reset(self) -> None:
        """Put the arm at ``home`` at rest (sponge hanging free), the reference on it, no external
        force, the sensor filter at zero and the target at the home tool-tip pose."""
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self._home_key)
        d.xfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)
        d.qpos[self._sponge_q] = self._sponge_free_q()
        mujoco.mj_forward(m, d)
        n = self.robot.ndof
        q_home = np.array(d.qpos[:n])
        self.ik.reset(q_home)
        x, R = self.ik.site_pose(self._tcp_id)
        self.setpoints.reset(x, R, q_home)
        self.impedance.reference.set_reference(x, R, np.zeros(6), q_home, np.zeros(n))
        self.impedance.reference.set_feedforward(np.zeros(n), np.zeros(n))
        self.impedance.update_dynamics()
        self.sensor.reset()
        self.speed_monitor.reset()
        tip, _ = self.ik.site_pose(self.ik.frame_site_id)
        self._target_pos[:] = tip
        self._has_quat = False
        self._has_vel = False
        self._fresh = True
        self._tick = 1  # update_dynamics just ran; the next refresh is dynamics_every ticks away

    # -- task layer ------------------------------------------------------------------------

    def set_target(
        self,
        pos: np.ndarray,
        vel: np.ndarray | None = None,
        quat: np.ndarray | None = None,
    ) -> None:
        """Task-space target of the tool tip for the end of the next task tick.

        Args:
            pos: tool-tip position, world, m.
            vel: target velocity, world, m/s; when given it is the translational damping
                reference ``ẋ_ref`` of the tick (otherwise the reference's finite difference).
            quat: orientation (w, x, y, z) of the ``tool_tip`` site; ``None``: tool pointing down
                (the ``home`` orientation).
        """
        if (type(pos) is not np.ndarray or pos.shape != (3,)) and np.shape(pos) != (3,):
            raise ConfigError(f"pos must have 3 elements, got shape {np.shape(pos)}")
        tp = self._target_pos
        tp[...] = pos
        a, b, c = tp.tolist()
        if not math.isfinite(a + b + c):
            raise DivergenceError(f"non-finite target position {tp.tolist()}")
        if vel is None:
            self._has_vel = False
        else:
            if (type(vel) is not np.ndarray or vel.shape != (3,)) and np.shape(vel) != (3,):
                raise ConfigError(f"vel must have 3 elements, got shape {np.shape(vel)}")
            tv = self._target_vel
            tv[...] = vel
            a, b, c = tv.tolist()
            if not math.isfinite(a + b + c):
                raise DivergenceError(f"non-finite target velocity {tv.tolist()}")
            self._has_vel = True
        if quat is None:
            self._has_quat = False
        else:
            qv = self._quat_in  # checked first: a bad quat leaves the target as it was
            fast = type(quat) is np.ndarray and quat.dtype is _F64 and quat.shape == (4,)
            qv[...] = quat if fast else check_vector("quat", quat, 4)
            if not all(map(math.isfinite, qv.tolist())):
                raise ConfigError(f"quat must be finite, got {qv.tolist()}")
            nrm = math.sqrt(float(qv.dot(qv)))  # np.linalg.norm's own sqrt(x · x)
            if not nrm > 0.0:
                raise ConfigError("quat must be a non-zero quaternion (w, x, y, z)")
            np.divide(qv, nrm, out=self._target_quat)
            self._has_quat = True

    def move_to(self, pos: np.ndarray, duration_s: float, quat: np.ndarray | None = None) -> None:
        """Ramp the target from the current IK reference to ``pos`` (and orientation ``quat``, wxyz;
        ``None``: tool pointing down) with a smoothstep profile over ``duration_s`` (whole task
        ticks, at least one; orientation by spherical interpolation), stepping the cell."""
        check_positive("duration_s", duration_s)
        x0, R0 = self.ik.site_pose(self.ik.frame_site_id)
        start = np.array(x0)
        q0 = np.zeros(4)
        mujoco.mju_mat2Quat(q0, np.ascontiguousarray(R0).reshape(9))
        q1 = np.array(self.ik.home_quat if quat is None else quat, dtype=float)
        q1 /= np.linalg.norm(q1)
        if float(q0 @ q1) < 0.0:
            q1 = -q1
        goal = np.asarray(pos, dtype=float)
        ticks = max(round(duration_s / self.task_dt), 1)
        for i in range(1, ticks + 1):
            s = i / ticks
            s = s * s * (3.0 - 2.0 * s)
            self.set_target(start + s * (goal - start), quat=slerp(q0, q1, s))
            self.step_task()

    def _setpoint(self) -> None:
        """The control chain of one tick up to the setpoint: target → IK → setpoint."""
        self.ik.step(self._target_pos, self._target_quat if self._has_quat else None, self.task_dt)
        self.setpoints.advance(self._target_vel if self._has_vel else None)

    def step_task(self) -> None:
        """One task tick: IK and setpoint, then the tick loop (:mod:`wiping.cell.loop`):
        ``substeps`` physics steps with the impedance at the physics rate
        (``control.torque_law``), one F/T sample and the watch of the joints' speeds and the
        torques per step; then the stability check and the joint-speed monitor
        (:class:`~wiping.cell.monitor.SpeedMonitor`: with ``control.joint_speed_stop`` it raises
        :class:`~wiping.errors.JointSpeedLimitError`)."""
        due = self._tick % self._dyn_every == 0
        self._tick += 1
        self._setpoint()
        suspect = self.loop.run(due)
        self._fresh = self.loop.refreshes_kinematics
        if suspect:
            self._check()
        self.speed_monitor.after_tick()

    def _check(self) -> None:
        """Raise :class:`DivergenceError` on a MuJoCo warning (the counters are zeroed by
        :meth:`reset`), a non-finite velocity (MuJoCo itself flags non-finite qpos/qvel/qacc) or a
        measured contact force above ``safety_limit_n`` (last sample of the tick). The reason
        carries no time: the caller knows its own clock."""
        counts = self._warnings
        if np.count_nonzero(counts):
            i = int(np.flatnonzero(counts)[0])
            raise DivergenceError(
                f"MuJoCo warning {mujoco.mjtWarning(i).name} (info {self.data.warning[i].lastinfo})"
            )
        qv = self._qvel
        if not math.isfinite(qv.dot(qv)):
            raise DivergenceError("non-finite state")
        f = self._raw_force
        if not f.dot(f) <= self._force_limit_sq:
            raise DivergenceError(
                f"measured contact force {math.sqrt(float(f @ f)):.1f} N exceeds the safety "
                f"limit of {self.config.safety_limit_n:g} N"
            )

    # -- external inputs ---------------------------------------------------------------------

    def apply_tool_force(self, f_world: np.ndarray) -> None:
        """Push on the sponge/pad body (below the F/T sensor, so the sensor sees it), world frame,
        N, at the body's centre of mass; held until changed (``reset`` clears it)."""
        self.data.xfrc_applied[self._sponge_body, :3] = f_world

    def set_marker(self, i: int, pos: np.ndarray) -> None:
        """Move mocap marker ``i`` (0: ``marker1``, 1: ``marker2``) to ``pos`` (world, m)."""
        if not 0 <= i < len(self._markers):
            raise ConfigError(
                f"marker index must be in [0, {len(self._markers) - 1}], got {i}"
                if self._markers
                else "this scene has no markers (SceneParams.markers = False)"
            )
        self.data.mocap_pos[self._markers[i]] = pos
        self._fresh = False

    def set_hand(self, pos: np.ndarray) -> None:
        """Move the tutor's hand (mocap body ``hand``; scenes with markers) to ``pos``, world, m."""
        if self._hand < 0:
            raise ConfigError("this scene has no hand (SceneParams.markers = False)")
        self.data.mocap_pos[self._hand] = pos
        self._fresh = False

    # -- state -------------------------------------------------------------------------------

    def _refresh(self) -> None:
        """Kinematics and velocities of the current state (after the last ``mj_step2``)."""
        if not self._fresh:
            m, d = self.model, self.data
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_comVel(m, d)
            self._fresh = True

    @property
    def time(self) -> float:
        """Simulation time, s."""
        return float(self.data.time)

    @property
    def surface_params(self) -> SurfaceParams:
        """The table surface of the scene."""
        return self.config.scene.surface

    def tool_tip_pos(self) -> np.ndarray:
        """Position of the ``tool_tip`` site (pad bottom, moves with the sponge), world, m."""
        if not self._fresh:
            self._refresh()
        tip: np.ndarray = self._tip_pos.copy()
        return tip

    def tool_tip_vel(self) -> np.ndarray:
        """Linear velocity of the ``tool_tip`` site, world, m/s."""
        self._refresh()
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._tip_id, self._vel6, 0
        )
        return self._vel6[3:].copy()

    def tcp_twist(self) -> tuple[np.ndarray, np.ndarray]:
        """Angular and linear velocity of the rigid ``tcp`` site (the pad bottom at zero
        compression), world, rad/s and m/s: joint kinematics only (what encoders measure)."""
        self._refresh()
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._tcp_id, self._vel6, 0
        )
        return self._vel6[:3].copy(), self._vel6[3:].copy()

    def frame_jacobian(self) -> np.ndarray:
        """[J_p; J_r], the 6 × n Jacobian of the IK's frame site over the arm's joints at the
        current state (world frame; a new array)."""
        self._refresh()
        jac = self._jac
        mujoco.mj_jacSite(self.model, self.data, jac[:3], jac[3:], self.ik.frame_site_id)
        return jac[:, : self.robot.ndof].copy()

    def tool_axis(self) -> np.ndarray:
        """Unit tool axis, from the flange toward the pad (``tcp``'s z axis), world."""
        self._refresh()
        return np.array(self.data.site_xmat[self._tcp_id][[2, 5, 8]])

    def pad_center(self) -> np.ndarray:
        """Centre of the spherical pad (moves with the sponge), world, m."""
        self._refresh()
        return np.array(self.data.geom_xpos[self._pad_id])

    def measured_force_world(self) -> np.ndarray:
        """Filtered F/T estimate of the contact force on the tool, world frame, N."""
        return self.sensor.force_world()

    def true_contact_force_world(self) -> np.ndarray:
        """Ground truth: the sum of the pad's contact forces, force on the pad, world frame, N
        (of the last physics step, like the sensor's last sample; the model's contact sensor,
        :class:`~wiping.control.sensor.PadContactForce`)."""
        out = np.empty(3)
        self._true_force.into(out)
        return out

    def joint_speed_ratio(self) -> float:
        """The arm's fastest joint against its rated speed now (in the current state),
        ``max_i |q̇_i| / q̇_max,i`` (the spec's limits,
        :attr:`~wiping.scene.robots.RobotSpec.qd_max`). Above 1 the simulated arm moves faster
        than the real one may: MuJoCo's joints have no speed limit, only the IK's reference is
        limited (to ``control.ik.velocity_scale`` of the spec); the joint-speed monitor
        (``control.joint_speed_stop``) stops the cell when it lasts. :meth:`tick_speed_ratio` is
        its largest value over the last tick's physics steps."""
        r = (self._arm_qvel * self._inv_qd_max).tolist()  # |q̇ᵢ| / q̇ᵢ,max = |q̇ᵢ / q̇ᵢ,max|
        return math.nan if any(map(math.isnan, r)) else max(map(abs, r))

    def tick_speed_ratio(self) -> float:
        """:meth:`joint_speed_ratio` after each physics step of the last task tick, the largest
        (0 before the first tick)."""
        return self.speed_monitor.tick_peak()

    def tick_saturated_steps(self) -> int:
        """The last task tick's physics steps in which any actuator's torque, as the law computed
        it, was on or outside its ``ctrlrange`` (MuJoCo clamps it; :mod:`wiping.cell.monitor`)."""
        return self.speed_monitor.tick_saturated_steps()

    def state_into(self, out: np.ndarray) -> None:
        """The recorded state into ``out``, a contiguous float array of shape (21,), with one
        kinematics refresh: ``(tool_pos, tool_axis, pad_center, ω_tip, tool_vel, force_meas,
        force_true)``, 3 entries each, the values :meth:`tool_tip_pos`, :meth:`tool_axis`,
        :meth:`pad_center`, the tool tip's angular velocity (world), :meth:`tool_tip_vel`,
        :meth:`measured_force_world` and :meth:`true_contact_force_world` return (the first
        three read in one gather, :mod:`wiping.control.gather`)."""
        if not self._fresh:
            self._refresh()
        g = self._pose_gather
        if g is None:
            out[0:3] = self._tip_pos
            out[3:6] = self._tcp_axis
            out[6:9] = self._pad_pos
        else:
            g[0].take(g[1], out=out[:9], mode="clip")
        m, d = self.model, self.data
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, self._tip_id, out[9:15], 0)
        self.sensor.force_world_into(out[15:18])
        self._true_force.into(out[18:21])

    def _sponge_free_q(self) -> float:
        """Sponge coordinate where the spring carries the sponge's own weight (no contact)."""
        m, d = self.model, self.data
        axis = d.xaxis[self._sponge_jnt]
        g_along = float(np.dot(m.opt.gravity, axis))
        q_spring = float(m.qpos_spring[self._sponge_q])
        return q_spring + self._sponge_mass * g_along / self.k_env
