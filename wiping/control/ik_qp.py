"""The ``"bounds"`` backend's QP of one differential-IK tick, assembled on the arm's dofs.

:mod:`wiping.control.ik` states the problem (mink's frame and posture tasks, the configuration and
velocity limits, the sponge's dof frozen). Freezing a dof and deleting it are the same QP, so
:class:`BoundsQP` builds it on the arm's ``n`` dofs alone and hands the two box limits to daqp as
simple bounds, with every matrix and vector allocated once (none per tick).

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
about 10⁻⁹ rad: while wiping with the tool held down ``θ`` is about 10⁻⁶ rad and ``ρ`` below
1.5 mm) and no bound is active at its solution. Otherwise it solves with mink's own
``FrameTask.compute_error`` and ``compute_jacobian``, i.e. exactly mink's QP: at once when the
tick's error is too large for the world form (a tool following a curved table turns about
10⁻³ rad a tick, so every such tick; the world form's QP is then not solved), and again after
the world form's solution when a bound binds there (the residual's weighting then matters at
first order).
"""

from __future__ import annotations

import math
from ctypes import c_int

import daqp
import mink
import mujoco
import numpy as np

from wiping.control.orientation import ORIENT_L, orientation_error_map
from wiping.errors import DivergenceError, ModelError

WORLD_RESIDUAL_TOL = 1e-9
"""Largest ``|θ| (|ρ| + |θ| · 1 m)`` (m rad) of a tick's task error for which the ``"bounds"``
backend keeps its world-frame residuals: mink's body-frame residuals differ from them by terms of
this order, which change ``Δq`` by about as much (measured: 0.8 rad per m rad)."""


class BoundsQP:
    """The ``"bounds"`` backend's QP on the IK's :class:`mink.Configuration` and mink's tasks and
    limits (:class:`~wiping.control.ik.TaskIK` builds them): per tick :meth:`world_residual` or
    :meth:`mink_residual`, then :meth:`solve`, which leaves ``Δq`` in :attr:`dq`.

    The configuration's MjData holds the reference: ``q_ref`` in ``qpos[:n]`` (the arm's dofs come
    first) and ``q̇_ref`` in its otherwise unused ``qvel[:n]``, which :meth:`solve` writes.

    Args:
        cfg: the IK's configuration.
        frame: the frame task (cost, gain and LM damping; its target for :meth:`mink_residual`).
        posture: the posture task (one cost for every arm joint).
        config_limit: the configuration limit (the joints' bounds and the gain γ).
        qd_max: the velocity limits the IK uses, rad/s, one per arm joint (``n`` of them).
        q_post: the posture task's target ``q*`` of the arm, rad (``n``).
        frame_site_id: the frame task's site.
        home_quat: the site's home orientation (wxyz): the target orientation ``None``.
        damping: the QP's global LM damping μ.
    """

    def __init__(
        self,
        cfg: mink.Configuration,
        frame: mink.FrameTask,
        posture: mink.PostureTask,
        config_limit: mink.ConfigurationLimit,
        qd_max: np.ndarray,
        q_post: np.ndarray,
        frame_site_id: int,
        home_quat: np.ndarray,
        damping: float,
    ) -> None:
        n = len(qd_max)
        self._n = n
        self._cfg, self._frame = cfg, frame
        self._init_weights(frame, posture, q_post, damping)
        self._init_bounds(config_limit, qd_max)
        self._init_rows(posture.gain)
        self._init_buffers()
        self._init_world_task(frame_site_id, home_quat)
        self._res_hot = (
            cfg.model, cfg.data, self._jacp, self._jacr, frame_site_id, self._site_pos,
            self._z_pos, self._site_mat, self._z_rot4, self._z7,
        )  # fmt: skip
        self._qp_hot = (
            self._H, self._Hdiag, self._Wfn.T, self._Wfn, self._zq, self._q, self._SnT, self._z,
            self._c, self._Mb, self._LU, self._ub, self._lb, self._A0, self._sense, self._qd,
        )  # fmt: skip

    def _init_weights(
        self,
        frame: mink.FrameTask,
        posture: mink.PostureTask,
        q_post: np.ndarray,
        damping: float,
    ) -> None:
        """The tasks' weights in mink's residual form (:meth:`solve`) and the LM dampings."""
        n = self._n
        fcost = np.asarray(frame.cost, dtype=float)
        self._fcost_col = fcost[:, None].copy()  # W_f = diag(c_f) J
        self._fcost_pos = frame.gain * fcost  # −r_f = α diag(c_f) (−r_w) or α diag(c_f) e_f
        self._unit_costs = bool(np.all(self._fcost_pos == 1.0) and np.all(fcost == 1.0))
        pcost = float(np.asarray(posture.cost)[0])
        if not np.all(np.asarray(posture.cost)[:n] == pcost):
            raise ModelError("the posture cost must be the same for every arm joint")
        self._pcost_sq = pcost * pcost
        self._pcost_neg = -posture.gain * pcost
        self._q_post = np.array(q_post)
        self._damping = float(damping)
        self._lm_frame = float(frame.lm_damping)
        self._lm_post = float(posture.lm_damping)
        self._lm = self._lm_frame > 0.0 or self._lm_post > 0.0
        self._h_shift = self._pcost_sq + self._damping
        # scalars of the per-tick ufuncs as 0-d arrays (a Python float is converted every call)
        self._h_shift0 = np.array(self._h_shift)

    def _init_bounds(self, config_limit: mink.ConfigurationLimit, qd_max: np.ndarray) -> None:
        """The joints' bounds scaled by γ and the buffers of the velocity bounds (set for a ``dt``
        by :meth:`set_velocity_bounds`)."""
        n = self._n
        self._qd_max = qd_max
        self._lower = np.array(config_limit.lower[:n])
        self._upper = np.array(config_limit.upper[:n])
        self._gain = float(config_limit.gain)
        self._glower = self._gain * self._lower
        self._gupper = self._gain * self._upper
        self._lim = np.zeros(n)
        self._nlim = np.zeros(n)
        self.dt = -1.0
        """The ``dt`` of the current velocity bounds (none yet: −1)."""
        self._dt0 = np.array(1.0)
        self._lim2 = np.zeros(2 * n)  # [q̇_max dt; −q̇_max dt]
        self._margin = np.zeros(2 * n)
        self._margin_scale = np.zeros(2 * n)  # [1/(γ q̇_max dt); −1/(γ q̇_max dt)]
        self._free_ticks = 0

    def _init_rows(self, posture_gain: float) -> None:
        """The stacked vector ``z``, the cost rows ``S`` and the bound rows ``M_b``."""
        n, nv = self._n, self._cfg.model.nv
        # z = [−r_f (6); q (n); 1]; S = [W_f; α_p c_p² I; −α_p c_p² q*ᵀ] ((7 + n) × nv), so that
        # c = S[:, :n]ᵀ z and H = W_fᵀ W_f + (c_p² + μ) I; the bounds are LU = M_b z (solve).
        k_post = posture_gain * self._pcost_sq
        m = 6 + n + 1
        self._z = np.zeros(m)
        self._z[m - 1] = 1.0
        self._z6, self._zq = self._z[:6], self._z[6 : 6 + n]
        self._z_pos, self._z_rot4, self._z7 = self._z[:3], self._z[3:7], self._z[:7]
        self._S = np.zeros((m, nv))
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
        self._ub, self._lb = self._LU[:n], self._LU[n:]

    def _init_buffers(self) -> None:
        """daqp's arguments, ``Δq`` and the views of ``q_ref`` and ``q̇_ref`` in the MjData."""
        n, d = self._n, self._cfg.data
        self._rp = np.zeros(n)
        self._sense = np.zeros(n, dtype=c_int)
        self._A0 = np.zeros((0, n))
        self._H = np.zeros((n, n))
        self._Hdiag = self._H.reshape(-1)[:: n + 1]
        self._c = np.zeros(n)
        self.dq = np.zeros(n)
        """``Δq`` of the last :meth:`solve`, rad."""
        self._q = d.qpos[:n]
        self._qd = d.qvel[:n]

    def _init_world_task(self, frame_site_id: int, home_quat: np.ndarray) -> None:
        """The world-frame frame task (module docstring): views of the site in the MjData and the
        orientation rows ``M_z``."""
        d = self._cfg.data
        self._site_pos = d.site_xpos[frame_site_id]
        self._site_mat = d.site_xmat[frame_site_id]
        # [−θ; tr(R* Rᵀ)] = M_z vec(R), M_z = [−M(R*); vec(R*)ᵀ] (M: orientation_error_map)
        self._Mz = np.zeros((4, 9))
        self._Mz9 = self._Mz.reshape(36)
        self._Mz_home = self._orientation_rows(home_quat)
        self._R9 = np.zeros(9)

    @staticmethod
    def _orientation_rows(quat: np.ndarray) -> np.ndarray:
        """``M_z = [−M(R*); vec(R*)ᵀ]`` (4 × 9) of a target orientation ``q*`` (wxyz)."""
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
        return np.vstack([-orientation_error_map(R.reshape(3, 3)), R])

    def restart(self) -> None:
        """Compute the position bounds again on the next tick (the reference jumped)."""
        self._free_ticks = 0

    def set_velocity_bounds(self, dt: float) -> None:
        """``±q̇_max dt`` and the scales of :meth:`_position_bounds`' margin."""
        n = self._n
        np.multiply(self._qd_max, dt, out=self._lim)
        np.negative(self._lim, out=self._nlim)
        self._lim2[:n], self._lim2[n:] = self._lim, self._nlim
        inv = 1.0 / (self._gain * self._lim)
        self._margin_scale[:n], self._margin_scale[n:] = inv, -inv
        self.dt = dt
        self._dt0[...] = dt
        self._free_ticks = 0

    def world_residual(self, pos: np.ndarray, quat: np.ndarray | None) -> bool:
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

    def mink_residual(self) -> None:
        """``W_f`` and ``−r_f`` from mink's body-frame task toward its current target:
        ``W_f = diag(c_f) J_f``, ``−r_f = α diag(c_f) e_f``."""
        cfg, frame = self._cfg, self._frame
        err = frame.compute_error(cfg)
        jac = frame.compute_jacobian(cfg)
        np.multiply(jac, self._fcost_col, out=self._Wf)
        np.multiply(err, self._fcost_pos, out=self._z6)

    def solve(self, dt: float) -> bool:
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
        np.divide(x, self._dt0 if dt == self.dt else dt, out=qd)
        self.dq = x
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
            np.subtract(self._q, self._q_post, out=rp)
            rp *= self._pcost_neg
            mu += self._lm_post * float(rp @ rp)
        return mu


_NEG_ORIENT_L = -ORIENT_L

__all__ = ["WORLD_RESIDUAL_TOL", "BoundsQP"]
