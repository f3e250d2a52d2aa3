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
``DofFreezingTask`` note), so the default backend ``"bounds"`` assembles the QP from the mink tasks'
weighted residuals on the arm's dofs and hands the two box limits to daqp as simple bounds;
``"solve_ik"`` calls ``mink.solve_ik`` with a ``DofFreezingTask`` equality constraint instead (same
solution, about 2.5 × slower; the tests check they agree).

``solve_ik`` closes the whole task error in one ``dt``: targets must move smoothly (the cell feeds
the target of the next task tick); a large jump is spread over several ticks by the velocity limit.
The IK integrates its own reference configuration (it is not reset to the measured joints), so the
reference stays feasible and smooth while the arm is held back by contact.
"""

from __future__ import annotations

from collections.abc import Sequence
from ctypes import c_int
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np

from wiping._validation import check_choice, check_nonnegative, check_range
from wiping.errors import ConfigError, DivergenceError, ModelError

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
            default 0.98 leaves the impedance's small tracking error room below the spec: the
            iiwa's elbow (75 °/s) needs about 99 % of its limit at the centre of a 0.5 Hz ±0.12 m
            stroke, so the reference saturates briefly there (tip error ≈ 0.5 mm).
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
    velocity_scale: float = 0.98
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
        self.n = n
        self.frozen = list(range(n, model.nv))
        self.q_rest = np.zeros(model.nq)
        self.q_rest[:n] = home
        self.cfg = mink.Configuration(model, self.q_rest.copy())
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
        try:
            self.frame_site_id = model.site(params.frame_site).id
        except KeyError as exc:
            raise ModelError(f"model has no site {params.frame_site!r}") from exc
        home_pose = self.cfg.get_transform_frame_to_world(params.frame_site, "site")
        self.frame.set_target(home_pose)
        # Home orientation of the frame site (tool pointing down).
        self.home_quat = np.array(home_pose.wxyz_xyz[:4])
        self._target = np.array(home_pose.wxyz_xyz)  # the next target (wxyz, xyz), our own buffer
        # Bounds.
        self._lower = np.array(self.config_limit.lower[:n])
        self._upper = np.array(self.config_limit.upper[:n])
        self._gain = float(self.config_limit.gain)
        self._glower = self._gain * self._lower
        self._gupper = self._gain * self._upper
        self._lim = np.zeros(n)
        self._nlim = np.zeros(n)
        self._lim_dt = -1.0
        self._diag = np.diag_indices(n)
        # Task weights (mink's residual form, see _solve_bounds).
        fcost = np.asarray(self.frame.cost, dtype=float)
        self._fcost_col = fcost[:, None].copy()
        self._fcost_neg = -self.frame.gain * fcost
        pcost = float(np.asarray(self.posture.cost)[0])
        if not np.all(np.asarray(self.posture.cost)[:n] == pcost):
            raise ModelError("the posture cost must be the same for every arm joint")
        self._pcost = pcost
        self._pcost_sq = pcost * pcost
        self._pcost_neg = -self.posture.gain * pcost
        self._q_post = np.array(self.q_rest[:n])
        self._damping = float(params.damping)
        self._Wf = np.zeros((6, n))
        self._rf = np.zeros(6)
        self._rp = np.zeros(n)
        self._lb = np.zeros(n)
        self._ub = np.zeros(n)
        self._tmp = np.zeros(n)
        self._sense = np.zeros(n, dtype=c_int)
        self._A0 = np.zeros((0, n))
        self._H = np.zeros((n, n))
        self._c = np.zeros(n)
        self._v = np.zeros(model.nv)
        self.qd_ref = self._v[:n]
        self.q = self.cfg.data.qpos[:n]  # view: the reference configuration

    def reset(self, q_arm: np.ndarray) -> None:
        """Restart the reference at the arm configuration ``q_arm`` (sponge at rest)."""
        q = self.q_rest.copy()
        q[: self.n] = q_arm
        self.cfg.update(q)
        self._v[:] = 0.0

    def site_pose(self, site_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Position and 3 × 3 orientation of a site at the reference configuration (copies)."""
        d = self.cfg.data
        return np.array(d.site_xpos[site_id]), np.array(d.site_xmat[site_id]).reshape(3, 3)

    def solve(self, pos: np.ndarray, quat: np.ndarray | None, dt: float) -> JointReference:
        """One IK step toward the target pose (``quat`` wxyz; ``None``: tool pointing down).

        Integrates the reference configuration by ``Δq`` and returns it with ``q̇_ref = Δq/dt``.
        """
        tgt = self._target
        tgt[:4] = self.home_quat if quat is None else quat
        tgt[4:] = pos
        self.frame.set_target(mink.SE3(wxyz_xyz=tgt))
        v = self._solve_mink(dt) if self.params.backend == "solve_ik" else self._solve_bounds(dt)
        self.cfg.integrate_inplace(v, dt)
        return JointReference(q=np.array(self.q), qd=np.array(self.qd_ref))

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
        return self._v

    def _solve_bounds(self, dt: float) -> np.ndarray:
        """The QP of ``mink.solve_ik`` on the arm's dofs, with the limits as simple bounds.

        mink's weighted residuals: frame ``W_f = diag(c_f) J_f``, ``r_f = −α diag(c_f) e_f``,
        ``μ_f = λ_f ‖r_f‖²``; posture ``W_p = c_p I``, ``r_p = −α_p c_p (q − q*)``, ``μ_p`` alike;
        ``H = Σ Wᵀ W + (μ + damping) I``, ``c = −Σ rᵀ W``.
        """
        n, cfg, frame, post = self.n, self.cfg, self.frame, self.posture
        err = frame.compute_error(cfg)
        jac = frame.compute_jacobian(cfg)
        Wf = self._Wf
        np.multiply(jac[:, :n], self._fcost_col, out=Wf)
        rf = self._rf
        np.multiply(err, self._fcost_neg, out=rf)
        rp = self._rp
        np.subtract(self.q, self._q_post, out=rp)
        rp *= self._pcost_neg
        mu = self._damping
        if frame.lm_damping > 0.0:
            mu += frame.lm_damping * float(rf @ rf)
        if post.lm_damping > 0.0:
            mu += post.lm_damping * float(rp @ rp)
        H, c = self._H, self._c
        np.dot(Wf.T, Wf, out=H)
        H[self._diag] += self._pcost_sq + mu
        np.dot(rf, Wf, out=c)
        c += self._pcost * rp
        np.negative(c, out=c)
        # Bounds: γ (q_min − q) ≤ Δq ≤ γ (q_max − q) and |Δq| ≤ q̇_max dt.
        if dt != self._lim_dt:
            np.multiply(self.qd_max, dt, out=self._lim)
            np.negative(self._lim, out=self._nlim)
            self._lim_dt = dt
        gq = self._tmp
        np.multiply(self.q, self._gain, out=gq)
        np.subtract(self._gupper, gq, out=self._ub)
        np.minimum(self._ub, self._lim, out=self._ub)
        np.subtract(self._glower, gq, out=self._lb)
        np.maximum(self._lb, self._nlim, out=self._lb)
        x, _, flag, _ = daqp.solve(H, c, self._A0, self._ub, self._lb, self._sense)
        if flag < 1:
            raise DivergenceError(f"IK: daqp found no solution (exit flag {flag})")
        np.clip(x, self._lb, self._ub, out=x)  # remove daqp's feasibility tolerance (~1e-9)
        np.divide(x, dt, out=self.qd_ref)
        return self._v


__all__ = ["BACKENDS", "IKParams", "JointReference", "TaskIK"]
