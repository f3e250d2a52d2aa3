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
dofs and hands the two box limits to daqp as simple bounds; ``"solve_ik"`` calls
``mink.solve_ik`` with a ``DofFreezingTask`` equality constraint instead (the reference; the tests
check the two agree).

The ``"bounds"`` backend first builds the frame task in **world** axes from ``mj_jacSite`` on the
IK's own MjData (``J_w``, world-aligned at the site) with the residual target
``r_w = (ρ, θ) = (p* − p, log(R* Rᵀ))`` (world rotation vector, from quaternions)::

    min_Δq  ½ ‖W_f (J_w Δq − α r_w)‖² + ½ ‖W_p (Δq + α_p (q − q*))‖² + ½ μ ‖Δq‖²

mink's body-frame form is ``e_f = −log(T*⁻¹ T)``, ``J_f = −jlog(T*⁻¹ T) J_b`` with
``J_b = diag(Rᵀ, Rᵀ) J_w``. For a small error ``jlog = I + O(e)`` and
``e_f = −diag(Rᵀ, Rᵀ) r_w + O(e²)``: the two residuals differ by a rotation, which leaves each
cost block's norm and so the QP unchanged, plus second-order terms, of which the largest couple
the two halves, ``O(|θ| |ρ|)`` (the translation part of the SE(3) log and ``jlog``'s off-diagonal
block). While no bound is active the frame task is met exactly (up to the posture regulariser,
``c_p² = 10⁻⁶``), and the two forms give ``Δq`` that differ by about ``0.8 |θ| |ρ|`` (rad, for
``ρ`` in m and ``θ`` in rad; measured against ``mink.solve_ik``). The backend keeps the world
form when ``|θ| (|ρ| + |θ| · 1 m) ≤`` :data:`WORLD_RESIDUAL_TOL` (10⁻⁹ m rad, so ``Δq`` within
about 10⁻⁹ rad: while wiping ``θ`` is about 10⁻⁶ rad and ``ρ`` below 1.5 mm) and no bound is
active at its solution; otherwise (a bound binds and the residual's weighting matters at first
order, or the tick's error is large) it solves again with mink's own ``FrameTask.compute_error``
and ``compute_jacobian``, i.e. exactly mink's QP.

``solve_ik`` closes the whole task error in one ``dt``: targets must move smoothly (the cell feeds
the target of the next task tick); a large jump is spread over several ticks by the velocity limit.
The IK integrates its own reference configuration (it is not reset to the measured joints), so the
reference stays feasible and smooth while the arm is held back by contact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from ctypes import c_int
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np

from wiping.control.orientation import ORIENT_L, orientation_error_map
from wiping.errors import ConfigError, DivergenceError, ModelError
from wiping.util.validation import check_choice, check_nonnegative, check_range

BACKENDS: tuple[str, ...] = ("bounds", "solve_ik")
WORLD_RESIDUAL_TOL = 1e-9
"""Largest ``|θ| (|ρ| + |θ| · 1 m)`` (m rad) of a tick's task error for which the ``"bounds"``
backend keeps its world-frame residuals: mink's body-frame residuals differ from them by terms of
this order, which change ``Δq`` by about as much (measured: 0.8 rad per m rad)."""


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
        self._mink_backend = params.backend == "solve_ik"
        self._init_qp(model)

    def _init_qp(self, model: mujoco.MjModel) -> None:
        """Weights and buffers of the ``"bounds"`` backend's QP (no allocation per tick)."""
        n, params = self.n, self.params
        # Task weights (mink's residual form, see _solve_qp).
        fcost = np.asarray(self.frame.cost, dtype=float)
        self._fcost_col = fcost[:, None].copy()  # W_f = diag(c_f) J
        self._fcost_pos = self.frame.gain * fcost  # −r_f = α diag(c_f) (−r_w) or α diag(c_f) e_f
        self._unit_costs = bool(np.all(self._fcost_pos == 1.0) and np.all(fcost == 1.0))
        pcost = float(np.asarray(self.posture.cost)[0])
        if not np.all(np.asarray(self.posture.cost)[:n] == pcost):
            raise ModelError("the posture cost must be the same for every arm joint")
        self._pcost_sq = pcost * pcost
        self._pcost_neg = -self.posture.gain * pcost
        self._q_post = np.array(self.q_rest[:n])
        self._damping = float(params.damping)
        self._lm_frame = float(self.frame.lm_damping)
        self._lm_post = float(self.posture.lm_damping)
        # z = [−r_f (6); q (n); 1]; S = [W_f; α_p c_p² I; −α_p c_p² q*ᵀ] ((7 + n) × nv), so that
        # c = S[:, :n]ᵀ z and H = W_fᵀ W_f + (c_p² + μ) I; the bounds are LU = M_b z (_solve_qp).
        k_post = self.posture.gain * self._pcost_sq
        m = 6 + n + 1
        self._z = np.zeros(m)
        self._z[m - 1] = 1.0
        self._z6, self._zq = self._z[:6], self._z[6 : 6 + n]
        self._z_pos, self._z_rot4, self._z7 = self._z[:3], self._z[3:7], self._z[:7]
        self._S = np.zeros((m, model.nv))
        for j in range(n):  # scalar by scalar: a huge cost times a zero entry stays zero
            self._S[6 + j, j] = k_post
            if self._q_post[j] != 0.0:
                self._S[6 + n, j] = -k_post * float(self._q_post[j])
        self._Wf = self._S[:6]
        self._jacp, self._jacr = self._S[:3], self._S[3:6]
        self._Wfn, self._SnT = self._S[:6, :n], self._S[:, :n].T
        self._Mb = np.zeros((2 * n, m))  # [γ q_max − γ q; γ q_min − γ q]
        self._Mb[:n, 6 : 6 + n] = -self._gain * np.eye(n)
        self._Mb[n:, 6 : 6 + n] = -self._gain * np.eye(n)
        self._Mb[:n, m - 1] = self._gupper
        self._Mb[n:, m - 1] = self._glower
        self._LU = np.zeros(2 * n)
        self._lim2 = np.zeros(2 * n)  # [q̇_max dt; −q̇_max dt]
        self._margin = np.zeros(2 * n)
        self._margin_scale = np.zeros(2 * n)  # [1/(γ q̇_max dt); −1/(γ q̇_max dt)]
        self._free_ticks = 0
        self._ub, self._lb = self._LU[:n], self._LU[n:]
        self._rp = np.zeros(n)
        self._sense = np.zeros(n, dtype=c_int)
        self._A0 = np.zeros((0, n))
        self._H = np.zeros((n, n))
        self._Hdiag = self._H.reshape(-1)[:: n + 1]
        self._c = np.zeros(n)
        self._dq = np.zeros(n)
        self._v = self.cfg.data.qvel  # q̇_ref lives in the IK's own (otherwise unused) qvel
        self._v[:] = 0.0
        self.qd_ref = self._v[:n]
        self.q = self.cfg.data.qpos[:n]  # view: the reference configuration
        # Configuration.update() without a q is mj_kinematics and mj_comPos (and the equality
        # constraints, which this model has none of): called directly on the hot path
        self._fk = (model, self.cfg.data) if model.neq == 0 else None
        # World-frame frame task (see the module docstring): views into the IK's own MjData.
        d = self.cfg.data
        self._site_pos = d.site_xpos[self.frame_site_id]
        self._site_mat = d.site_xmat[self.frame_site_id]
        # [−θ; tr(R* Rᵀ)] = M_z vec(R), M_z = [−M(R*); vec(R*)ᵀ] (M: orientation_error_map)
        self._Mz = np.zeros((4, 9))
        self._Mz9 = self._Mz.reshape(36)
        self._Mz_home = self._orientation_rows(self.home_quat)
        self._R9 = np.zeros(9)
        self.exact_solves = 0
        """Ticks of the ``"bounds"`` backend that solved again with mink's residuals."""
        self._lm = self._lm_frame > 0.0 or self._lm_post > 0.0
        self._h_shift = self._pcost_sq + self._damping
        # scalars of the per-tick ufuncs as 0-d arrays (a Python float is converted every call)
        self._h_shift0 = np.array(self._h_shift)
        self._dt0 = np.array(1.0)
        self._res_hot = (
            model, d, self._jacp, self._jacr, self.frame_site_id, self._site_pos, self._z_pos,
            self._site_mat, self._z_rot4, self._z7,
        )  # fmt: skip
        self._qp_hot = (
            self._H, self._Hdiag, self._Wfn.T, self._Wfn, self._zq, self.q, self._SnT, self._z,
            self._c, self._Mb, self._LU, self._ub, self._lb, self._A0, self._sense, self.qd_ref,
        )  # fmt: skip

    @staticmethod
    def _orientation_rows(quat: np.ndarray) -> np.ndarray:
        """``M_z = [−M(R*); vec(R*)ᵀ]`` (4 × 9) of a target orientation ``q*`` (wxyz)."""
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
        return np.vstack([-orientation_error_map(R.reshape(3, 3)), R])

    def reset(self, q_arm: np.ndarray) -> None:
        """Restart the reference at the arm configuration ``q_arm`` (sponge at rest)."""
        q = self.q_rest.copy()
        q[: self.n] = q_arm
        self.cfg.update(q)
        self._v[:] = 0.0
        self._free_ticks = 0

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
        # The "bounds" backend: world residuals first; mink's own if a bound is active at that
        # solution or the world form is not kept (module docstring, _world_residual).
        if dt != self._lim_dt:
            self._set_velocity_bounds(dt)
        keep = self._world_residual(pos, quat)
        if self._solve_qp(dt) or not keep:
            self.exact_solves += 1
            self._mink_residual(pos, self.home_quat if quat is None else quat)
            self._solve_qp(dt)
        q = self.q
        q += self._dq  # q_ref += Δq (hinges: integrate_inplace's q + q̇_ref dt)
        fk = self._fk
        if fk is None:
            self.cfg.update()
        else:
            mujoco.mj_kinematics(*fk)
            mujoco.mj_comPos(*fk)

    def _set_velocity_bounds(self, dt: float) -> None:
        """``±q̇_max dt`` and the scales of :meth:`_position_bounds`' margin."""
        n = self.n
        np.multiply(self.qd_max, dt, out=self._lim)
        np.negative(self._lim, out=self._nlim)
        self._lim2[:n], self._lim2[n:] = self._lim, self._nlim
        inv = 1.0 / (self._gain * self._lim)
        self._margin_scale[:n], self._margin_scale[n:] = inv, -inv
        self._lim_dt = dt
        self._dt0[...] = dt
        self._free_ticks = 0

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
        return self._v

    def _world_residual(self, pos: np.ndarray, quat: np.ndarray | None) -> bool:
        """``W_f = diag(c_f) J_w`` and ``−r_f = α diag(c_f) (−r_w)`` of the world-frame frame
        task (module docstring): ``−r_w = (p − p*, −θ)`` with ``θ = M(R*) vec(R) =
        ½ vee(R* Rᵀ − R R*ᵀ)`` (``sin``, not the angle: equal to ``O(θ³)``, and only used for
        ``θ`` of 10⁻⁵ rad or less). Returns whether the world form is kept: the rotation is
        within 90° (``tr(R* Rᵀ) > 1``) and ``|θ| (|ρ| + |θ| · 1 m)`` within
        :data:`WORLD_RESIDUAL_TOL` (the second-order terms in which the two forms differ)."""
        m, d, jacp, jacr, sid, site_pos, z_pos, site_mat, z_rot4, z7 = self._res_hot
        mujoco.mj_jacSite(m, d, jacp, jacr, sid)
        np.subtract(site_pos, pos, out=z_pos)
        if quat is None:
            Mz = self._Mz_home
        else:
            Mz = self._Mz
            mujoco.mju_quat2Mat(self._R9, quat)
            _NEG_ORIENT_L.dot(self._R9, out=self._Mz9[:27])
            Mz[3] = self._R9
        Mz.dot(site_mat, out=z_rot4)  # [−θ; tr] (tr sits where q is copied later)
        px, py, pz, rx, ry, rz, tr = z7.tolist()
        rho = math.sqrt(px * px + py * py + pz * pz)
        theta = math.sqrt(rx * rx + ry * ry + rz * rz)
        if not self._unit_costs:
            self._Wf *= self._fcost_col
            self._z6 *= self._fcost_pos
        return tr > 1.0 and theta * (rho + theta * 1.0) <= WORLD_RESIDUAL_TOL

    def _mink_residual(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """``W_f`` and ``−r_f`` from mink's body-frame task: ``W_f = diag(c_f) J_f``,
        ``−r_f = α diag(c_f) e_f``."""
        cfg, frame = self.cfg, self.frame
        self._set_mink_target(pos, quat)
        err = frame.compute_error(cfg)
        jac = frame.compute_jacobian(cfg)
        np.multiply(jac, self._fcost_col, out=self._Wf)
        np.multiply(err, self._fcost_pos, out=self._z6)

    def _solve_qp(self, dt: float) -> bool:
        """Solve the QP of the current ``W_f``, ``r_f`` with daqp; ``q̇_ref = Δq/dt``. Returns
        whether a bound is active at the solution.

        mink's weighted residuals: frame ``W_f``, ``r_f``, ``μ_f = λ_f ‖r_f‖²``; posture
        ``W_p = c_p I``, ``r_p = −α_p c_p (q − q*)``, ``μ_p`` alike;
        ``H = W_fᵀ W_f + (c_p² + μ) I`` with ``μ = damping + μ_f + μ_p``, and
        ``c = −W_fᵀ r_f − c_p r_p = W_fᵀ (−r_f) + α_p c_p² (q − q*) = S[:, :n]ᵀ z``. Bounds:
        ``max(γ (q_min − q), −q̇_max dt) ≤ Δq ≤ min(γ (q_max − q), q̇_max dt)``, the first
        terms as one product ``M_b z``.
        """
        H, Hdiag, WfT, Wf, zq, q, SnT, z, c, Mb, LU, ub, lb, A0, sense, qd = self._qp_hot
        WfT.dot(Wf, out=H)
        Hdiag += (self._h_shift + self._lm_mu()) if self._lm else self._h_shift0  # + μ I
        zq[...] = q
        SnT.dot(z, out=c)
        if self._free_ticks > 0:  # the bounds are ±q̇_max dt (set by _position_bounds)
            self._free_ticks -= 1
        else:
            Mb.dot(z, out=LU)
            self._position_bounds()
        x, _, flag, info = daqp.solve(H, c, A0, ub, lb, sense)
        if flag < 1:
            raise DivergenceError(f"IK: daqp found no solution (exit flag {flag})")
        # remove daqp's feasibility tolerance (~1e-9)
        np.minimum(x, ub, out=x)
        np.maximum(x, lb, out=x)
        np.divide(x, self._dt0 if dt == self._lim_dt else dt, out=qd)
        self._dq = x
        return bool(np.count_nonzero(info["lam"]))

    def _position_bounds(self) -> None:
        """Clamp the raw bounds ``LU = [γ (q_max − q); γ (q_min − q)]`` by the velocity limit and
        count the ticks for which the position limits cannot bind.

        While ``γ (q_max − q) ≥ q̇_max dt`` (and likewise below) the bounds are exactly
        ``±q̇_max dt``; as ``|Δq| ≤ q̇_max dt`` per tick, that lasts at least
        ``t = min_j (γ (q_max − q)_j − q̇_max,j dt) / (γ q̇_max,j dt)`` more ticks (and likewise
        below); the next ``⌊t⌋ − 1`` ticks then skip the computation."""
        LU, ub, lb = self._LU, self._ub, self._lb
        np.subtract(LU, self._lim2, out=self._margin)
        self._margin *= self._margin_scale
        ticks = math.floor(float(self._margin.min())) - 1
        np.minimum(ub, self._lim, out=ub)
        np.maximum(lb, self._nlim, out=lb)
        self._free_ticks = ticks if ticks > 0 else 0

    def _lm_mu(self) -> float:
        """The Levenberg-Marquardt terms ``μ_f + μ_p`` (zero by default)."""
        z6 = self._z6
        mu = self._lm_frame * float(z6 @ z6)
        if self._lm_post > 0.0:
            rp = self._rp
            np.subtract(self.q, self._q_post, out=rp)
            rp *= self._pcost_neg
            mu += self._lm_post * float(rp @ rp)
        return mu


_NEG_ORIENT_L = -ORIENT_L

__all__ = ["BACKENDS", "IKParams", "JointReference", "TaskIK"]
