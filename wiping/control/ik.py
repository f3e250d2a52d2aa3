"""Task-space targets to a feasible joint reference: differential IK with mink.

Each task tick solves one quadratic program in the joint displacement ``Δq`` (mink's formulation)::

    min_Δq  ½ ‖W_f (J_f Δq + α e_f)‖² + ½ ‖W_p (Δq + α e_p)‖² + ½ μ ‖Δq‖²
    s.t.    γ (q_min − q) ≤ Δq ≤ γ (q_max − q)          (mink.ConfigurationLimit, gain γ)
            −q̇_max dt ≤ Δq ≤ q̇_max dt                   (mink.VelocityLimit, spec velocities)

* frame task (``mink.FrameTask``) on the site ``tool_tip``: error ``e_f`` is the body twist from
  the target pose to the site (mink's **body-frame** Jacobian ``J_f``, not ``mj_jacSite``'s
  world-aligned one); target position from the caller, orientation default "tool pointing down" =
  the ``home`` orientation of the site;
* posture task (``mink.PostureTask``) toward ``home`` with a small cost (nullspace regulariser);
* solver daqp. ``q_ref ← q_ref + Δq``, ``q̇_ref = Δq / dt``.

mink's configuration holds the whole model, including the sponge's slide joint. The IK keeps it
frozen at 0 (zero compression), where ``tool_tip`` coincides with the rigid ``tcp`` site: targets
are poses of the uncompressed pad bottom. Freezing a dof and deleting it are the same QP (mink's
``DofFreezingTask`` note), so the default backend ``"bounds"`` assembles the QP itself on the arm's
dofs and hands the two box limits to daqp as simple bounds (:mod:`wiping.control.ik_qp`: its
frame task in world axes while the tick's error is small, mink's own residuals otherwise);
``"solve_ik"`` calls ``mink.solve_ik`` with a ``DofFreezingTask`` equality constraint instead (the
reference; the tests check the two agree).

``solve_ik`` closes the whole task error in one ``dt``: targets must move smoothly (the cell feeds
the target of the next task tick); a large jump is spread over several ticks by the velocity limit.
The IK integrates its own reference configuration (it is not reset to the measured joints), so the
reference stays feasible and smooth while the arm is held back by contact.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from wiping.control.ik_qp import WORLD_RESIDUAL_TOL, BoundsQP
from wiping.errors import ConfigError, ModelError
from wiping.util.validation import check_choice, check_nonnegative, check_range

BACKENDS: tuple[str, ...] = ("bounds", "solve_ik")


@dataclass(frozen=True)
class IKParams:
    """Weights and limits of the differential IK.

    Attributes:
        position_cost: frame-task weight of the position error (per metre), >= 0.
        orientation_cost: frame-task weight of the orientation error (per radian), >= 0.
        posture_cost: posture-task weight toward ``home`` (per radian), >= 0.
        frame_lm_damping: Levenberg-Marquardt damping of the frame task, >= 0.
        damping: global LM damping of the QP, >= 0.
        limit_gain: gain γ of ``mink.ConfigurationLimit``, in (0, 1].
        velocity_scale: fraction of the spec joint velocity limits the IK may use, in (0, 1]. The
            default 0.95, the tempo governor's margin (``control.speed_margin``), leaves the
            impedance's tracking error room below the rating: the governor keeps a DMP's path
            within it, and where the pace is not the DMP's (the demonstration, a person leading
            the tool) the reference saturates there instead (the iiwa's elbow, 75 °/s, needs about
            97 % of its rating at the centre of a 0.5 Hz ±0.12 m stroke).
        frame_site: site of the frame task.
        solver: QP solver (``"daqp"``).
        backend: ``"bounds"`` (QP from mink's tasks with box bounds, default) or ``"solve_ik"``.
    """

    position_cost: float = 1.0
    orientation_cost: float = 1.0
    posture_cost: float = 1e-3
    frame_lm_damping: float = 0.0
    damping: float = 1e-12
    limit_gain: float = 0.95
    velocity_scale: float = 0.95
    frame_site: str = "tool_tip"
    solver: str = "daqp"
    backend: str = "bounds"

    def __post_init__(self) -> None:
        check_nonnegative("position_cost", self.position_cost)
        check_nonnegative("orientation_cost", self.orientation_cost)
        check_nonnegative("posture_cost", self.posture_cost)
        check_nonnegative("frame_lm_damping", self.frame_lm_damping)
        check_nonnegative("damping", self.damping)
        check_range("limit_gain", self.limit_gain, 0.0, 1.0, lo_open=True)
        check_range("velocity_scale", self.velocity_scale, 0.0, 1.0, lo_open=True)
        check_choice("solver", self.solver, ("daqp",))
        check_choice("backend", self.backend, BACKENDS)


@dataclass(frozen=True)
class JointReference:
    """What one IK step produces: the arm's reference configuration and its velocity.

    Attributes:
        q: joint positions ``q_ref`` of the arm, rad (a copy).
        qd: joint velocities ``q̇_ref = Δq / dt``, rad/s (a copy).
    """

    q: np.ndarray
    qd: np.ndarray


class TaskIK:
    """Differential IK of one arm on its own :class:`mink.Configuration` (own MjData).

    Args:
        model: the scene; the arm's joints must be hinges occupying qpos/dofs ``0 .. n-1``.
        joint_names: the arm's joints, in dof order.
        qd_max: the arm's joint velocity limits, rad/s (the IK uses ``velocity_scale`` of them).
        home: the arm's rest posture (posture-task target and start), rad.
        params: weights and limits.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        joint_names: Sequence[str],
        qd_max: Sequence[float],
        home: Sequence[float],
        params: IKParams,
    ) -> None:
        self.params = params
        self.model = model
        names = tuple(joint_names)
        if len(qd_max) != len(names) or len(home) != len(names):
            raise ConfigError(
                f"qd_max and home must have one entry per joint ({len(names)}), "
                f"got {len(qd_max)} and {len(home)}"
            )
        n = _arm_dofs(model, names)
        self.n = n
        self.frozen = list(range(n, model.nv))
        self.q_rest = np.zeros(model.nq)
        self.q_rest[:n] = home
        self.cfg = mink.Configuration(model, self.q_rest.copy())
        self._init_tasks(names, qd_max)
        try:
            self.frame_site_id = model.site(params.frame_site).id
        except KeyError as exc:
            raise ModelError(f"model has no site {params.frame_site!r}") from exc
        home_pose = self.cfg.get_transform_frame_to_world(params.frame_site, "site")
        self.frame.set_target(home_pose)
        # Home orientation of the frame site (tool pointing down).
        self.home_quat = np.array(home_pose.wxyz_xyz[:4])
        self._target = np.array(home_pose.wxyz_xyz)  # the next target (wxyz, xyz), our own buffer
        self._mink_backend = params.backend == "solve_ik"
        self._v = self.cfg.data.qvel  # q̇_ref lives in the IK's own (otherwise unused) qvel
        self._v[:] = 0.0
        self.qd_ref = self._v[:n]
        self.q = self.cfg.data.qpos[:n]  # view: the reference configuration
        # Configuration.update() without a q is mj_kinematics and mj_comPos (and the equality
        # constraints, which this model has none of): called directly on the hot path
        self._fk = (model, self.cfg.data) if model.neq == 0 else None
        self._qp = BoundsQP(
            self.cfg,
            self.frame,
            self.posture,
            self.config_limit,
            self.qd_max,
            q_post=self.q_rest[:n],
            frame_site_id=self.frame_site_id,
            home_quat=self.home_quat,
            damping=params.damping,
        )
        self.exact_solves = 0
        """Ticks of the ``"bounds"`` backend that solved again with mink's residuals."""

    def _init_tasks(self, names: tuple[str, ...], qd_max: Sequence[float]) -> None:
        """mink's frame and posture tasks (the latter toward ``q_rest``), its configuration and
        velocity limits (``velocity_scale`` of ``qd_max``) and the frozen dofs' constraint."""
        model, params = self.model, self.params
        self.frame = mink.FrameTask(
            params.frame_site,
            "site",
            position_cost=params.position_cost,
            orientation_cost=params.orientation_cost,
            lm_damping=params.frame_lm_damping,
        )
        self.posture = mink.PostureTask(model, cost=params.posture_cost)
        self.posture.set_target(self.q_rest)
        self.config_limit = mink.ConfigurationLimit(model, gain=params.limit_gain)
        self.qd_max = np.array(qd_max, dtype=float) * params.velocity_scale
        self.velocity_limit = mink.VelocityLimit(
            model, {name: float(v) for name, v in zip(names, self.qd_max, strict=True)}
        )
        self._freeze = mink.DofFreezingTask(model, self.frozen) if self.frozen else None

    def reset(self, q_arm: np.ndarray) -> None:
        """Restart the reference at the arm configuration ``q_arm`` (sponge at rest)."""
        q = self.q_rest.copy()
        q[: self.n] = q_arm
        self.cfg.update(q)
        self._v[:] = 0.0
        self._qp.restart()

    def reference_sources(
        self, site_id: int
    ) -> tuple[mujoco.MjData, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The IK's MjData and read-only views of ``q_ref``, ``q̇_ref`` and the position and
        3 × 3 orientation of a site at ``q_ref``, all in that MjData (one gather can read them,
        :mod:`wiping.control.gather`); they follow every :meth:`step` and :meth:`reset`."""
        pos, mat = self.site_views(site_id)
        q, qd = self.q.view(), self.qd_ref.view()
        q.flags.writeable = False
        qd.flags.writeable = False
        return self.cfg.data, q, qd, pos, mat

    def site_views(self, site_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Position (3) and 3 × 3 orientation of a site at the reference configuration as
        read-only views of the IK's own MjData: they follow every :meth:`step` and :meth:`reset`
        (do not keep values across them; :meth:`site_pose` gives copies)."""
        d = self.cfg.data
        pos, mat = d.site_xpos[site_id], d.site_xmat[site_id].reshape(3, 3)
        pos.flags.writeable = False
        mat.flags.writeable = False
        return pos, mat

    def site_pose(self, site_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Position and 3 × 3 orientation of a site at the reference configuration (copies)."""
        d = self.cfg.data
        return np.array(d.site_xpos[site_id]), np.array(d.site_xmat[site_id]).reshape(3, 3)

    def solve(self, pos: np.ndarray, quat: np.ndarray | None, dt: float) -> JointReference:
        """One IK step toward the target pose (``quat`` wxyz; ``None``: tool pointing down).

        Integrates the reference configuration by ``Δq`` and returns it with ``q̇_ref = Δq/dt``
        (copies; :meth:`step` is the same step without them).
        """
        self.step(pos, quat, dt)
        return JointReference(q=np.array(self.q), qd=np.array(self.qd_ref))

    def step(self, pos: np.ndarray, quat: np.ndarray | None, dt: float) -> None:
        """:meth:`solve` in place: afterwards :attr:`q` and :attr:`qd_ref` (views of the IK's own
        buffers, valid until the next step) hold ``q_ref`` and ``q̇_ref``, and the IK's MjData
        holds the kinematics of ``q_ref`` (:meth:`site_pose`)."""
        if self._mink_backend:
            self._set_mink_target(pos, self.home_quat if quat is None else quat)
            self.cfg.integrate_inplace(self._solve_mink(dt), dt)
            return
        # The "bounds" backend: world residuals first; mink's own if the world form is not kept
        # (then its QP is not solved at all) or a bound is active at its solution
        # (wiping.control.ik_qp).
        qp = self._qp
        if dt != qp.dt:
            qp.set_velocity_bounds(dt)
        keep = qp.world_residual(pos, quat)
        if not keep or qp.solve(dt):
            self.exact_solves += 1
            self._set_mink_target(pos, self.home_quat if quat is None else quat)
            qp.mink_residual()
            qp.solve(dt)
        q = self.q
        q += qp.dq  # q_ref += Δq (hinges: integrate_inplace's q + q̇_ref dt)
        fk = self._fk
        if fk is None:
            self.cfg.update()
        else:
            mujoco.mj_kinematics(*fk)
            mujoco.mj_comPos(*fk)

    def _set_mink_target(self, pos: np.ndarray, quat: np.ndarray) -> None:
        tgt = self._target
        tgt[:4] = quat
        tgt[4:] = pos
        self.frame.set_target(mink.SE3(wxyz_xyz=tgt))

    def _solve_mink(self, dt: float) -> np.ndarray:
        p = self.params
        v = mink.solve_ik(
            self.cfg,
            [self.frame, self.posture],
            dt,
            p.solver,
            p.damping,
            limits=[self.config_limit, self.velocity_limit],
            constraints=[self._freeze] if self._freeze is not None else None,
        )
        self._v[:] = v
        self._v[self.n :] = 0.0
        ret: np.ndarray = self._v
        return ret


def _arm_dofs(model: mujoco.MjModel, names: tuple[str, ...]) -> int:
    """The number of the arm's joints ``names``, which must be hinges occupying qpos/dofs
    ``0 .. n-1`` of a model without free/ball joints."""
    jids = []
    for name in names:
        try:
            jids.append(model.joint(name).id)
        except KeyError as exc:
            raise ModelError(f"model has no joint {name!r}") from exc
    jids_arr = np.array(jids)
    n = len(jids)
    if not (
        np.array_equal(model.jnt_dofadr[jids_arr], np.arange(n))
        and np.array_equal(model.jnt_qposadr[jids_arr], np.arange(n))
        and np.all(model.jnt_type[jids_arr] == mujoco.mjtJoint.mjJNT_HINGE)
    ):
        raise ModelError("the arm's joints must be hinges occupying qpos/dofs 0 .. n-1")
    if model.nq != model.nv:
        raise ModelError("the IK needs a model without free/ball joints (nq == nv)")
    return n


__all__ = ["BACKENDS", "WORLD_RESIDUAL_TOL", "IKParams", "JointReference", "TaskIK"]
