"""Cartesian impedance control of the tool centre point: the law of
:mod:`wiping.control.impedance_law` on a MuJoCo model, at the physics rate.

Rates: ``Λ``, ``D``, ``Nᵀ`` and ``D_n`` change slowly and are refreshed by
:meth:`CartesianImpedance.update_dynamics` (every ``control.dynamics_every`` task ticks in
:class:`wiping.cell.WipingCell`, default 4); ``τ_ff`` once per task tick; ``J``, ``x``, ``R``,
``q``, ``q̇`` and ``b`` are read every step. Call :meth:`~CartesianImpedance.compute` between
``mj_step1`` and ``mj_step2`` so that it sees the kinematics, ``qfrc_bias`` and the mass-matrix
factorisation of the current state. The default torque law is the law linearised over a task
tick (:meth:`~CartesianImpedance.linearize`, :meth:`~CartesianImpedance.compute_linearized`);
:meth:`~CartesianImpedance.compute` is the exact law at every step.

Every buffer is a buffer of the tick's :class:`~wiping.control.workspace.Workspace`
(:mod:`wiping.control.layout` declares them), so that the compiled tick of
:mod:`wiping.cell.physics_loop` computes in the same memory.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from wiping.control.gather import gather_index
from wiping.control.impedance_law import (
    PROJECTORS,
    ImpedanceParams,
    damping_from_ratio,
    nullspace_projector_t,
    task_inertia,
)
from wiping.control.orientation import orientation_error_map as orientation_error_map
from wiping.control.reference import ImpedanceReference
from wiping.control.workspace import Dims, Workspace
from wiping.errors import ConfigError, ModelError


def _inverse_into(a: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``a⁻¹`` into ``out`` (returned): :func:`numpy.linalg.inv`, with a singular ``a`` giving
    non-finite entries instead of :class:`numpy.linalg.LinAlgError`, as the compiled tick's
    elimination does (a run then stops as diverged)."""
    try:
        out[...] = np.linalg.inv(a)
    except np.linalg.LinAlgError:
        out[...] = math.nan
    return out


class CartesianImpedance:
    """Cartesian impedance of one :class:`mujoco.MjData`; writes the arm torques to ``data.ctrl``.

    The arm's dofs must be ``0 .. n_act − 1`` with actuator ``i`` a gear-1 motor on dof ``i`` (the
    contract's models); other dofs (the sponge) follow.

    Per step: :meth:`compute`. Per task tick: :meth:`set_reference` (setpoint pose, twist, joint
    reference), optionally :meth:`interpolate_to` (linear interpolation until the next tick) and
    :meth:`update_dynamics`. All buffers are preallocated; the per-step path does not allocate.

    Args:
        model, data: the cell's model and data.
        params: the gains.
        site: the controlled site.
        workspace: the tick's memory (:class:`~wiping.control.workspace.Workspace`), shared with
            the cell's sensor and loop; ``None``: one of its own, which :meth:`linearize` may
            resize for another number of physics steps.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        params: ImpedanceParams,
        *,
        site: str = "tcp",
        workspace: Workspace | None = None,
    ) -> None:
        self.params = params
        self.model = model
        self.data = data
        try:
            self.site_id = model.site(site).id
        except KeyError as exc:
            raise ModelError(f"model has no site {site!r}") from exc
        nu, nv = model.nu, model.nv
        trn = model.actuator_trnid[:, 0]
        if not np.array_equal(model.jnt_dofadr[trn], np.arange(nu)) or np.any(
            model.actuator_gear[:, 0] != 1.0
        ):
            raise ModelError("actuator i must be a gear-1 motor on dof i (arm dofs first)")
        self.n = n = nu
        self.workspace = Workspace.private(Dims(n, nv)) if workspace is None else workspace
        if (self.workspace.dims.n, self.workspace.dims.nv) != (n, nv):
            raise ConfigError(f"workspace must be for n = {n}, nv = {nv}: {self.workspace.dims}")
        self.K = params.stiffness
        self._two_zeta = 2.0 * np.array([params.damping_ratio] * 3 + [params.rot_damping_ratio] * 3)
        self._kn = np.full(n, params.nullspace_stiffness_nm_per_rad)
        self._m2zeta_n = -2.0 * params.nullspace_damping_ratio
        self._reg = float(params.lambda_regularization)
        self._dynamic = params.projector == "dynamic"
        self.lo = np.array(model.actuator_ctrlrange[:, 0])
        self.hi = np.array(model.actuator_ctrlrange[:, 1])
        self._init_step_buffers(model)
        self._init_dynamics(nv)
        self._init_reference()
        self._init_linearized(model)
        # Views into MjData (fixed buffers for the lifetime of ``data``).
        xpos = data.site_xpos[self.site_id]
        xmat = data.site_xmat[self.site_id]
        self._xpos, self._xmat = xpos, xmat
        self._q_n, self._qvel_n, self._bias_n = data.qpos[:n], data.qvel[:n], data.qfrc_bias[:n]
        self._ctrl = data.ctrl
        self._gather = gather_index(data, (self._q_n, self._qvel_n, self._bias_n))
        if self._gather is not None:
            self._ws("index_law")[...] = self._gather[1]
        self._use_rows(self._ws("rows"))
        self._hot = (
            model, data, self.site_id, self._jacp, self._jacr, self.J, self._JT,
            self._ev[0:3], self._ev[3:6], self._ev[6:12], self._ev, self._G, self.F,
            self._tau_full, self._w, self._w[:n], self._w[n : 2 * n], self._NG, self._tn, self.tau,
            self.lo, self.hi, data.ctrl, xpos, xmat, data.qpos[:n], data.qvel[:n], data.qvel,
            data.qfrc_bias[:n], self.x_ref, self._Mrot, self.xd_ref, self.q_ref, self.qd_ref,
            self.dx, self.dq,
        )  # fmt: skip
        self.reference.set_reference(
            np.array(xpos), np.array(xmat).reshape(3, 3), np.zeros(6), np.array(data.qpos[:n]),
            np.zeros(n),
        )  # fmt: skip

    def _init_step_buffers(self, model: mujoco.MjModel) -> None:
        """Buffers of :meth:`compute` and the Jacobians."""
        n, nv = self.n, model.nv
        # MuJoCo writes [J̇; J] (12 × nv, the sponge's column is 0); linearize copies its arm
        # columns into the stack [Gᵀ; J̇; J; I] (contiguous, n columns) with
        # G = [Nᵀ K_n, −Nᵀ D_n, τ_ff] (n × (2n + 1)): [Gᵀ; J̇; J] gives the linearised law's
        # constant terms and [J; I] its stiffness and damping matrices, one product each.
        g0 = 2 * n + 1
        self._JdJ_full = self._ws("jdj")
        self.J = self._JdJ_full[6:]  # world-aligned site Jacobian [jacp; jacr]
        self._jacp, self._jacr = self.J[:3], self.J[3:]
        self._jdp, self._jdr = self._JdJ_full[:3], self._JdJ_full[3:6]
        self._JdJ_arm = self._JdJ_full[:, :n]
        self._BIG = self._ws("big")
        self._BIG[g0 + 12 :] = np.eye(n)
        self._JdJ_n = self._BIG[g0 : g0 + 12]  # [J̇; J] (arm)
        self._GJdJ_n = self._BIG[: g0 + 12]
        self._JI_n = self._BIG[g0 + 6 :]
        self._Jn3 = self._BIG[g0 + 6 : g0 + 12, None, :]  # view (6, 1, n): J (arm)
        self._JT = self.J.T
        self._ev = np.zeros(12)  # [e (6); ẋ − ẋ_ref (6)]
        self._G = self._ws("g")  # [diag K, −diag D]
        self._G[:, :6] = np.diag(self.K)
        self._Gd = self._G.reshape(-1)[6::13]  # view: the −D diagonal
        self.F = self._ws("f")
        self._tau_full = np.zeros(nv)
        self.tau = self._tau_full[:n]
        self._w = np.zeros(2 * n + 1)  # [q_ref − q; q̇ − q̇_ref; 1]
        self._w[2 * n] = 1.0
        self._NG = self._BIG[:g0].T  # view: [Nᵀ diag K_n, −Nᵀ diag D_n, τ_ff] (arm block)
        self._NGq, self._NGqd = self._NG[:, :n], self._NG[:, n : 2 * n]
        # view: Gᵀ's first 2n rows as (2, n, n),
        # [0, c, r] = (Nᵀ K_n)[r, c] and [1, c, r] = (−Nᵀ D_n)[r, c]
        self._GT3 = self._BIG[: 2 * n].reshape(2, n, n)
        self._tff = self._NG[:, 2 * n]  # view: the feedforward column
        self._Mqdd = self._ws("mqdd")
        self._Mqdd_n = self._Mqdd[:n]
        self._feedforward = self.params.feedforward
        self._joint_damping = np.array(model.dof_damping[:n])
        self._tn = np.zeros(n)

    def _init_dynamics(self, nv: int) -> None:
        """Buffers of :meth:`update_dynamics`."""
        n = self.n
        self._X = self._ws("x_minv")  # J M⁻¹
        self._A = self._ws("a6")  # J M⁻¹ Jᵀ
        self._Adiag = self._A.reshape(-1)[::7]
        self._Y = self._ws("y")
        self._Yn = self._Y[:, :n]
        self._JTn = self.J[:, :n].T
        self._N = self._ws("n_t")
        self._NT = self._N.T
        self._eye_n = np.eye(n)
        self._Mfull = self._ws("mfull")
        self._Mdiag = self._Mfull.reshape(-1)[:: nv + 1][:n]
        self._KnDn = self._ws("kndn")  # [K_n; −D_n] as columns
        self._KnDn[0] = self.params.nullspace_stiffness_nm_per_rad
        self._dn = self._KnDn[1, :, 0]
        self._dn_scale = self._m2zeta_n * math.sqrt(self.params.nullspace_stiffness_nm_per_rad)
        self._D_scale = self._ws("d_scale")
        self._D_scale[...] = self._two_zeta * np.sqrt(self.K)  # D = 2 ζ √K √Λ_ii
        self.D = self._ws("d6")
        self.Lambda: np.ndarray = self._ws("lam")
        self.Lambda[...] = np.eye(6)
        """``Λ`` of the last :meth:`update_dynamics` (always this array, updated in place)."""

    def _init_reference(self) -> None:
        """The reference (:class:`~wiping.control.reference.ImpedanceReference`, in the
        workspace's ``refv``) and the views of ``refv`` that the law reads."""
        g0 = 2 * self.n + 1
        self.reference = ImpedanceReference(
            self.model, self.data, self.workspace, self.K[:3], self._joint_damping,
            self._feedforward, self._tff, self._Mqdd,
        )  # fmt: skip
        """The tick's setpoint (:meth:`~wiping.control.reference.ImpedanceReference.set_tick`)."""
        r = self.reference
        self.x_ref, self.xd_ref, self.q_ref, self.qd_ref = r.x_ref, r.xd_ref, r.q_ref, r.qd_ref
        self.dx, self.dq, self._Mrot = r.dx, r.dq, r.mrot
        self._ev2 = self._ws("ev2")  # [e(q0) (6); −ẋ_ref (6)] of the linearised law
        self._ev2_pos, self._ev2_rot = self._ev2[:3], self._ev2[3:6]
        # [W | U_J̇ | U_J] with W = [q_ref, −q̇_ref, 1; Δq, 0, 0] and (linearize)
        # U_J̇ = [0; h F], U_J = [u; K (Δx, 0) − h D J̇ q̇]: [c0; c1] = [W | U_J̇ | U_J] [Gᵀ; J̇; J].
        self._Uext = self._ws("uext").reshape(2, g0 + 12)
        self._u = self._Uext[0, g0 + 6 :]
        self._hF = self._Uext[1, g0 : g0 + 6]
        self._c1J = self._Uext[1, g0 + 6 :]
        self._Kdx6 = self._ws("kdx6")  # [K Δx; 0]

    def _init_linearized(self, model: mujoco.MjModel) -> None:
        """Buffers of :meth:`linearize` and :meth:`compute_linearized` (no allocation per tick)."""
        n = self.n
        # QN = [Qᵀ | NGsT]: Q = [−K J, −D J] (6 × 2n), NGsT = [−(Nᵀ K_n)ᵀ; (−Nᵀ D_n)ᵀ] (2n × n),
        # so that [Aᵀ; Bᵀ] = QN [J; I] (linearize).
        self._QN = self._ws("qn")
        self._Q3 = self._QN[:, :6].T.reshape(
            6, 2, n
        )  # view: Q3[j, 0] = −K_j J_j, Q3[j, 1] = −D_j J_j
        self._NGsT3 = self._QN[:, 6:].reshape(2, n, n)  # view
        if not (np.shares_memory(self._Q3, self._QN) and np.shares_memory(self._NGsT3, self._QN)):
            raise AssertionError("Q3 and NGsT3 must be views of QN")  # pragma: no cover
        self._sgn3 = np.array([-1.0, 1.0]).reshape(2, 1, 1)
        self._h = float(model.opt.timestep)
        self._h0 = np.array(self._h)  # 0-d: no conversion of a Python float per call
        # Coef = [0, −h D; −K, −D] (12 × 2): [J̇; J] [q0, q̇0] ∘ Coef gives −h D J̇ q̇0, −K J q0 and
        # −D J q̇0 at once; its lower block, read as (6, 2, 1), is the (−K, −D) of Q3.
        self._Coef = self._ws("coef")
        self._Coef[6:, 0] = -self.K
        self._Coef_D = self._Coef[:, 1].reshape(2, 6)  # view: [−h D; −D]
        self._neg_h_1 = np.array([[-self._h], [-1.0]])
        self._negKD3 = self._Coef[6:].reshape(6, 2, 1)
        self._V2 = np.zeros((12, 2))  # [J̇; J] [q0, q̇0]
        self._W2 = np.zeros((12, 2))
        self._mhDJdqd, self._mKJq, self._mDJqd = self._W2[:6, 1], self._W2[6:, 0], self._W2[6:, 1]
        self._site_body = int(model.site_bodyid[self.site_id])
        self._PT = self._ws("pt")  # [Aᵀ; Bᵀ; I; c0ᵀ; c1ᵀ]
        self._PT[2 * n : 3 * n] = np.eye(n)
        self._PT_AB, self._PT_C = self._PT[: 2 * n], self._PT[3 * n :]
        self._i = 0
        self._steps = 0
        # MuJoCo clamps ctrl to ctrlrange itself when every actuator is ctrllimited.
        self._mujoco_clamps = bool(np.all(model.actuator_ctrllimited)) and not (
            model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL
        )

    # -- slowly varying terms ----------------------------------------------------------------

    def update_dynamics(self) -> None:
        """Recompute ``Λ``, ``D``, ``Nᵀ`` and ``D_n`` at the current state.

        Needs the kinematics and mass-matrix factorisation of the current state (after ``mj_step1``
        or ``mj_forward``). Same results as :func:`task_inertia`, :func:`damping_from_ratio` and
        :func:`nullspace_projector_t`, without allocating the intermediate products:
        ``D = 2 ζ √K √Λ_ii``, ``D_n = 2 ζ_n √K_n √M_ii``, and the nullspace columns
        ``[Nᵀ K_n, −Nᵀ D_n]`` and their transposes for the linearised law in one product each.
        """
        m, d = self.model, self.data
        J, X, A, Y, N = self.J, self._X, self._A, self._Y, self._N
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.site_id)
        mujoco.mj_solveM(m, d, X, J)  # rows of J M⁻¹ (M symmetric)
        X.dot(self._JT, out=A)
        self._Adiag += self._reg
        Lam = _inverse_into(A, self.Lambda)  # in place: the workspace's buffer
        D = self.D
        np.sqrt(Lam.diagonal(), out=D)
        D *= self._D_scale
        np.negative(D, out=self._Gd)
        np.multiply(D, self._neg_h_1, out=self._Coef_D)  # [−h D; −D] (also Q3's −D)
        # Arm block of Nᵀ: I − Jᵀ Λ J M⁻¹ (dynamic) or I − Jᵀ (J Jᵀ)⁻¹ J (pseudo-inverse).
        if self._dynamic:
            Lam.dot(X, out=Y)
        else:
            JJt = J @ self._JT
            JJt.flat[::7] += self._reg
            Y[:] = np.linalg.solve(JJt, J)
        self._JTn.dot(self._Yn, out=N)
        np.subtract(self._eye_n, N, out=N)
        mujoco.mj_fullM(m, d, self._Mfull)
        dn = self._dn
        np.sqrt(self._Mdiag, out=dn)
        dn *= self._dn_scale  # −D_n
        np.multiply(self._NT, self._KnDn, out=self._GT3)  # Gᵀ rows: (Nᵀ K_n)ᵀ, (−Nᵀ D_n)ᵀ
        np.multiply(self._GT3, self._sgn3, out=self._NGsT3)

    @property
    def nullspace_damping(self) -> np.ndarray:
        """``D_n`` of the last :meth:`update_dynamics`, N m s/rad."""
        return -self._dn

    # -- per step ----------------------------------------------------------------------------

    def compute(self) -> np.ndarray:
        """Write the clipped torques into ``data.ctrl`` and return them (a view; do not keep)."""
        (
            m, d, sid, jacp, jacr, J, JT, epos, erot, verr, ev, G, F, tau_full, w, wq, wqd, NG, tn,
            tau, lo, hi, ctrl, xpos, xmat, q, qd, qdall, bias, x_ref, Mrot, xd_ref, q_ref, qd_ref,
            dx, dq,
        ) = self._hot  # fmt: skip
        mujoco.mj_jacSite(m, d, jacp, jacr, sid)
        np.subtract(x_ref, xpos, out=epos)
        np.dot(Mrot, xmat, out=erot)
        np.dot(J, qdall, out=verr)
        verr -= xd_ref
        np.dot(G, ev, out=F)
        np.dot(JT, F, out=tau_full)
        np.subtract(q_ref, q, out=wq)
        np.subtract(qd, qd_ref, out=wqd)
        np.dot(NG, w, out=tn)
        tau += tn
        tau += bias
        np.minimum(tau, hi, out=tau)
        np.maximum(tau, lo, out=ctrl)
        if self.reference.interpolating:  # the setpoint of the next step (state time + 1 step)
            x_ref += dx
            q_ref += dq
        ret: np.ndarray = ctrl
        return ret

    # -- the linearised law ------------------------------------------------------------------

    def _use_rows(self, rows: np.ndarray) -> None:
        """``rows`` (the workspace's): one input row ``[q; q̇; b; 1; i]`` per physics step of a
        tick of ``len(rows)`` steps, and the views of them that the steps read."""
        n = self.n
        steps = rows.shape[0]
        self._steps = steps
        self._rows = rows
        rows[:, 3 * n] = 1.0
        rows[:, 3 * n + 1] = np.arange(steps)
        self._row = [rows[i] for i in range(steps)]
        self._row_in = [rows[i, : 3 * n] for i in range(steps)]
        self._row_parts = [(r[:n], r[n : 2 * n], r[2 * n : 3 * n]) for r in self._row_in]
        self._q0qd0 = rows[0, : 2 * n].reshape(2, n).T  # view (n × 2): [q0, q̇0]
        g = self._gather
        self._gather_idx = np.zeros(0, dtype=np.intp) if g is None else self._ws("index_law")
        take: Callable[..., np.ndarray] | None = None if g is None else g[0].take
        self._step_calls = [(take, self._row_in[i], self._row[i].dot) for i in range(steps)]

    def _ws(self, name: str) -> np.ndarray:
        return self.workspace[name]

    @property
    def gathered(self) -> bool:
        """Whether the state ``(q, q̇, qfrc_bias)`` is read in one gather by index
        (:func:`~wiping.control.gather.gather_index`; else array by array)."""
        return self._gather is not None

    @property
    def mujoco_clamps(self) -> bool:
        """Whether MuJoCo clamps ``ctrl`` to ``ctrlrange`` itself (every actuator
        ``ctrllimited``): the linearised law then writes the unclipped torques."""
        return self._mujoco_clamps

    @property
    def dynamic_projector(self) -> bool:
        """Whether the nullspace projector is the dynamically consistent one."""
        return self._dynamic

    def ports(self) -> dict[str, np.ndarray]:
        """The views of ``mjData`` the law reads and writes, by their names in
        :data:`wiping.control.layout.BUFFERS` (``span_law`` only when :attr:`gathered`)."""
        out = {"xmat": self._xmat, "xpos": self._xpos, "ctrl": self._ctrl}
        if self._gather is not None:
            out["span_law"] = self._gather[0]
        return out

    @property
    def regularization(self) -> float:
        """``λ`` added to the diagonal of ``J M⁻¹ Jᵀ`` before its inverse
        (:meth:`update_dynamics`)."""
        return self._reg

    @property
    def nullspace_damping_scale(self) -> float:
        """``−2 ζ_n √K_n``: ``−D_n = this · √M_ii`` (:meth:`update_dynamics`)."""
        return self._dn_scale

    @property
    def feedforward(self) -> bool:
        """Whether the law adds ``τ_ff = M q̈_ref + B q̇_ref`` (``ImpedanceParams.feedforward``)."""
        return self._feedforward

    @property
    def site_body(self) -> int:
        """The body of the TCP site (:meth:`linearize`'s ``mj_jacDot``)."""
        return self._site_body

    def linearize(self, steps: int = 1) -> None:
        """Linearise the law about the current state for the next ``steps`` calls of
        :meth:`compute_linearized` (one task tick).

        Call it where :meth:`compute` would run first (after ``mj_step1``), after the tick's
        reference (:attr:`reference`) and any :meth:`update_dynamics`. With ``q0`` the arm's
        configuration now, ``J`` its site Jacobian (arm columns) held over the tick,
        ``e(q) ≈ e0 − J (q − q0)`` and the setpoint ``x_ref + i Δx``, ``q_ref + i Δq``, the
        ``i``-th call (from 0) is::

            τ_i = clip(A q + B q̇ + c0 + i c1 + b(q, q̇))          b = qfrc_bias of that step
            A   = −Jᵀ K J − Nᵀ K_n                              B = −Jᵀ D J − Nᵀ D_n
            c0  = Jᵀ (K e0 + D ẋ_ref + K J q0) + Nᵀ (K_n q_ref + D_n q̇_ref) + τ_ff
            c1  = Jᵀ K (Δx, 0) + Nᵀ K_n Δq + h (J̇ᵀ F0 − Jᵀ D J̇ q̇0)

        with ``F0 = K e0 − D (J q̇0 − ẋ_ref)`` (also set as :attr:`F`): ``τ_0`` is the exact law,
        the drift of the held ``J`` is carried to first order in time by ``J̇`` (``mj_jacDot``).
        Stored as ``Pᵀ = [Aᵀ; Bᵀ; I; c0ᵀ; c1ᵀ]``, so that a step is one product
        ``τ_i = Pᵀᵀ [q; q̇; b; 1; i]``. What it neglects, and how the products are stacked:
        ``docs/simulation.md``, section 6.
        """
        if steps != self._steps:
            self._use_rows(self.workspace.reallocate("rows", steps))
        m, d, u = self.model, self.data, self._u
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.site_id)
        mujoco.mj_jacDot(m, d, self._jdp, self._jdr, self._xpos, self._site_body)
        self._JdJ_n[...] = self._JdJ_arm
        self._read_row0()  # [q0, q̇0, b0] (compute_linearized's first call uses it)
        np.multiply(self._Jn3, self._negKD3, out=self._Q3)
        self._QN.dot(self._JI_n, out=self._PT_AB)  # [Aᵀ; Bᵀ] = [−K J, −D J]ᵀ J + NGsT
        np.subtract(self.x_ref, self._xpos, out=self._ev2_pos)
        self._Mrot.dot(self._xmat, out=self._ev2_rot)
        self._G.dot(self._ev2, out=u)  # K e0 + D ẋ_ref
        self._JdJ_n.dot(self._q0qd0, out=self._V2)  # [J̇; J] [q0, q̇0]
        np.multiply(self._V2, self._Coef, out=self._W2)
        np.add(u, self._mDJqd, out=self.F)  # F0
        np.multiply(self.F, self._h0, out=self._hF)
        np.add(self._Kdx6, self._mhDJdqd, out=self._c1J)  # K (Δx, 0) − h D J̇ q̇0
        u -= self._mKJq  # + K J q0
        self._Uext.dot(self._GJdJ_n, out=self._PT_C)  # [c0; c1]
        self._i = 0

    def rewind(self) -> None:
        """Start the tick's steps again from the first, on the same linearisation (the next
        :meth:`compute_linearized` is the tick's first step)."""
        self._i = 0

    def _read_row0(self) -> None:
        """The first input row ``[q0; q̇0; b0]`` of the tick (the state now)."""
        take, row_in, _ = self._step_calls[0]
        if take is None:
            q, qd, b = self._row_parts[0]
            q[...] = self._q_n
            qd[...] = self._qvel_n
            b[...] = self._bias_n
        else:
            take(self._gather_idx, out=row_in, mode="clip")

    def compute_linearized(self) -> np.ndarray:
        """The law of :meth:`linearize` for the next physics step of the tick: writes the torques
        into ``data.ctrl`` and returns them (a view; do not keep). Between ``mj_step1`` and
        ``mj_step2``, like :meth:`compute`. The model's actuators are ``ctrllimited``, so MuJoCo
        clamps ``ctrl`` to ``ctrlrange`` as the exact law's clip does, and ``ctrl`` holds the
        unclipped torques (clipped here when the model does not clamp)."""
        i = self._i
        self._i = i + 1
        read, row_in, dot = self._step_calls[i]
        if not i:
            pass  # linearize read the first row
        elif read is None:
            q, qd, b = self._row_parts[i]
            q[...] = self._q_n
            qd[...] = self._qvel_n
            b[...] = self._bias_n
        else:
            read(self._gather_idx, out=row_in, mode="clip")
        ctrl = self._ctrl
        dot(self._PT, out=ctrl)
        if not self._mujoco_clamps:
            np.minimum(ctrl, self.hi, out=ctrl)
            np.maximum(ctrl, self.lo, out=ctrl)
        ret: np.ndarray = ctrl
        return ret


__all__ = [
    "PROJECTORS",
    "CartesianImpedance",
    "ImpedanceParams",
    "damping_from_ratio",
    "nullspace_projector_t",
    "orientation_error_map",
    "task_inertia",
]
