"""Cartesian impedance control of the tool centre point, in physical units.

Control law (joint torques of the arm, every physics step)::

    τ = Jᵀ F + Nᵀ τ₀ + τ_ff + b(q, q̇),                   clipped to the actuator ctrlrange
    F  = K e − D (ẋ − ẋ_ref)                             (task wrench at the TCP, world axes)
    e  = (x_ref − x,  ½ vee(R_ref Rᵀ − R R_refᵀ))         (position; orientation ≈ θ·axis, world)
    τ₀ = K_n (q_ref − q) − D_n (q̇ − q̇_ref)               (posture pull toward the IK reference)

* ``x``, ``R``: position and orientation of the rigid site ``tcp`` on the tool body (pad bottom at
  zero sponge compression, so the sponge's slide joint does not move it); ``J`` = ``mj_jacSite``
  (world-aligned, 6 × nv; its sponge column is zero). ``ẋ = J q̇``.
* ``K = diag(K_x, K_y, K_z, K_rx, K_ry, K_rz)`` in N/m and N m/rad: the rendered static stiffness
  (``F = K e`` at equilibrium). No inertia shaping: gains on an acceleration (as in
  operational-space control) would render ``Λ K`` instead.
* ``D = diag(2 ζ √(K_i Λ_ii))`` with the task-space inertia ``Λ = (J M⁻¹ Jᵀ)⁻¹`` (per world axis).
  Damping acts on the velocity *error* so that a moving reference is tracked without lag.
* ``Nᵀ`` projects the posture torque into the task's nullspace, either dynamically consistent,
  ``Nᵀ = I − Jᵀ Λ J M⁻¹``, or with the pseudo-inverse, ``Nᵀ = I − Jᵀ (J Jᵀ)⁻¹ J``.
  ``D_n,i = 2 ζ_n √(K_n M_ii)``.
* ``b = qfrc_bias`` (gravity, Coriolis and centrifugal terms, including the tool and sponge).
* ``τ_ff = M q̈_ref + B q̇_ref`` (``feedforward = True``, default; not projected): the inertial
  torque of the reference motion and the joints' passive damping ``B`` at the reference velocity,
  with ``q̈_ref`` the change of the IK's ``q̇_ref`` over a task tick. Without it the TCP lags a moving
  reference by ``Λ ẍ_ref / K`` (about 17 mm for the 0.5 Hz ±0.12 m stroke at K = 1000 N/m and
  Λ_x ≈ 14 kg); with it the free-space tracking error is below 1 mm. It is zero at rest, so the
  static stiffness is still exactly ``K``. ``feedforward = False`` gives the plain law.

Rates: ``Λ``, ``D``, ``Nᵀ`` and ``D_n`` change slowly and are refreshed by :meth:`update_dynamics`
(every ``control.dynamics_every`` task ticks in :class:`wiping.cell.WipingCell`, default 4);
``τ_ff`` once per task tick; ``J``, ``x``, ``R``, ``q``, ``q̇`` and ``b``
are read every step. Call :meth:`compute` between ``mj_step1`` and ``mj_step2`` so that it sees the
kinematics, ``qfrc_bias`` and the mass-matrix factorisation of the current state.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from wiping.control.gather import gather_index
from wiping.control.orientation import ORIENT_L as _ORIENT_L
from wiping.control.orientation import orientation_error_map as orientation_error_map
from wiping.control.setpoint import SetpointLayout, SetpointPair
from wiping.errors import ConfigError, ModelError
from wiping.util.validation import check_choice, check_range, check_vector

PROJECTORS: tuple[str, ...] = ("dynamic", "pseudoinverse")

try:  # numpy.linalg.inv's own kernel (the same LAPACK call), without its argument checks
    from numpy.linalg import _umath_linalg

    _INV_KERNEL: Callable[..., np.ndarray] | None = _umath_linalg.inv
except (ImportError, AttributeError):  # pragma: no cover - another numpy layout
    _INV_KERNEL = None


def _inv(a: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``a⁻¹`` of a square float64 matrix into ``out`` (returned) by the kernel
    :func:`numpy.linalg.inv` uses, without its argument checks. Unlike it, a singular ``a``
    gives non-finite entries (with NumPy's invalid-value warning; an error inside a run, which
    then stops as diverged) instead of ``LinAlgError``."""
    if _INV_KERNEL is None:  # pragma: no cover
        out[...] = np.linalg.inv(a)
        return out
    return _INV_KERNEL(a, signature="d->d", out=out)


@dataclass(frozen=True)
class ImpedanceParams:
    """Gains of the Cartesian impedance (physical units).

    These fields are also keys of a scenario's ``control`` section
    (:class:`~wiping.cell.ControlParams` extends this class with the rates).

    Attributes:
        stiffness_n_per_m: translational stiffness K (x, y, z world axes), N/m, each in
            [10, 1e6].
        rot_stiffness_nm_per_rad: rotational stiffness about the world axes, N m/rad, each in
            [0, 1e5].
        damping_ratio: ζ of the translational axes, in [0, 10]: ``D_i = 2 ζ √(K_i Λ_ii)``.
        rot_damping_ratio: ζ of the rotational axes, in [0, 10].
        nullspace_stiffness_nm_per_rad: posture stiffness K_n toward the IK reference, N m/rad,
            in [0, 1e4].
        nullspace_damping_ratio: ζ_n of the posture term, in [0, 10].
        projector: ``"dynamic"`` (dynamically consistent) or ``"pseudoinverse"`` nullspace.
        lambda_regularization: added to ``J M⁻¹ Jᵀ`` before inversion (units 1/kg), in [0, 1];
            keeps ``Λ`` finite near singularities.
        feedforward: add ``τ_ff = M q̈_ref + B q̇_ref`` (see the module docstring).
    """

    stiffness_n_per_m: tuple[float, float, float] = (1000.0, 1000.0, 2000.0)
    rot_stiffness_nm_per_rad: tuple[float, float, float] = (100.0, 100.0, 100.0)
    damping_ratio: float = 1.0
    rot_damping_ratio: float = 1.0
    nullspace_stiffness_nm_per_rad: float = 10.0
    nullspace_damping_ratio: float = 1.0
    projector: str = "dynamic"
    lambda_regularization: float = 1e-6
    feedforward: bool = True

    def __post_init__(self) -> None:
        for k in check_vector("stiffness_n_per_m", self.stiffness_n_per_m, 3):
            check_range("stiffness_n_per_m", k, 10.0, 1e6)
        for k in check_vector("rot_stiffness_nm_per_rad", self.rot_stiffness_nm_per_rad, 3):
            check_range("rot_stiffness_nm_per_rad", k, 0.0, 1e5)
        for name in ("damping_ratio", "rot_damping_ratio", "nullspace_damping_ratio"):
            check_range(name, getattr(self, name), 0.0, 10.0)
        check_range("nullspace_stiffness_nm_per_rad", self.nullspace_stiffness_nm_per_rad, 0.0, 1e4)
        check_choice("projector", self.projector, PROJECTORS)
        check_range("lambda_regularization", self.lambda_regularization, 0.0, 1.0)
        if not isinstance(self.feedforward, bool):
            raise ConfigError(f"feedforward must be true or false, got {self.feedforward!r}")

    @property
    def stiffness(self) -> np.ndarray:
        """``diag K`` as a 6-vector (translation, rotation)."""
        return np.array([*self.stiffness_n_per_m, *self.rot_stiffness_nm_per_rad], dtype=float)


# --------------------------------------------------------------------------------------------------
# Functional pieces (also used by the tests)


def damping_from_ratio(
    stiffness: np.ndarray, inertia_diag: np.ndarray, zeta: np.ndarray
) -> np.ndarray:
    """``D_i = 2 ζ_i √(K_i Λ_ii)`` (critically damped per axis for ζ = 1)."""
    return 2.0 * zeta * np.sqrt(np.maximum(stiffness * inertia_diag, 0.0))


def task_inertia(J: np.ndarray, JMinv: np.ndarray, reg: float) -> np.ndarray:
    """``Λ = (J M⁻¹ Jᵀ + reg I)⁻¹`` from ``J`` and ``J M⁻¹``."""
    A = JMinv @ J.T
    A.flat[:: A.shape[0] + 1] += reg
    return np.linalg.inv(A)


def nullspace_projector_t(
    J: np.ndarray, JMinv: np.ndarray, Lambda: np.ndarray, kind: str, reg: float
) -> np.ndarray:
    """``Nᵀ`` (nv × nv): ``I − Jᵀ Λ J M⁻¹`` (dynamic) or ``I − Jᵀ (J Jᵀ)⁻¹ J`` (pseudo-inverse)."""
    nv = J.shape[1]
    if kind == "dynamic":
        return np.eye(nv) - J.T @ (Lambda @ JMinv)
    JJt = J @ J.T
    JJt.flat[:: JJt.shape[0] + 1] += reg
    return np.eye(nv) - J.T @ np.linalg.solve(JJt, J)


def _two_terms(L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(index, coef)`` (each 2 × rows) with ``L v = coef[0] ∘ v[index[0]] + coef[1] ∘
    v[index[1]]`` for a matrix with at most two non-zeros per row."""
    index = np.zeros((2, L.shape[0]), dtype=np.intp)
    coef = np.zeros((2, L.shape[0]))
    for r, row in enumerate(L):
        (nz,) = np.nonzero(row)
        if nz.size > 2:
            raise ValueError(f"row {r} has {nz.size} non-zeros")
        index[: nz.size, r] = nz
        coef[: nz.size, r] = row[nz]
    return index, coef


# --------------------------------------------------------------------------------------------------
# The controller


class CartesianImpedance:
    """Cartesian impedance of one :class:`mujoco.MjData`; writes the arm torques to ``data.ctrl``.

    The arm's dofs must be ``0 .. n_act − 1`` with actuator ``i`` a gear-1 motor on dof ``i`` (the
    contract's models); other dofs (the sponge) follow.

    Per step: :meth:`compute`. Per task tick: :meth:`set_reference` (setpoint pose, twist, joint
    reference), optionally :meth:`interpolate_to` (linear interpolation until the next tick) and
    :meth:`update_dynamics`. All buffers are preallocated; the per-step path does not allocate.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        params: ImpedanceParams,
        *,
        site: str = "tcp",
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
        self._init_reference(model)
        self._init_linearized(model)
        # Views into MjData (fixed buffers for the lifetime of ``data``).
        xpos = data.site_xpos[self.site_id]
        xmat = data.site_xmat[self.site_id]
        self._xpos, self._xmat = xpos, xmat
        self._q_n, self._qvel_n, self._bias_n = data.qpos[:n], data.qvel[:n], data.qfrc_bias[:n]
        self._ctrl = data.ctrl
        self._gather = gather_index(data, (self._q_n, self._qvel_n, self._bias_n))
        self._resize_steps(1)
        self._hot = (
            model, data, self.site_id, self._jacp, self._jacr, self.J, self._JT,
            self._ev[0:3], self._ev[3:6], self._ev[6:12], self._ev, self._G, self.F,
            self._tau_full, self._w, self._w[:n], self._w[n : 2 * n], self._NG, self._tn, self.tau,
            self.lo, self.hi, data.ctrl, xpos, xmat, data.qpos[:n], data.qvel[:n], data.qvel,
            data.qfrc_bias[:n], self.x_ref, self._Mrot, self.xd_ref, self.q_ref, self.qd_ref,
            self.dx, self.dq,
        )  # fmt: skip
        self.set_reference(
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
        self._JdJ_full = np.zeros((12, nv))
        self.J = self._JdJ_full[6:]  # world-aligned site Jacobian [jacp; jacr]
        self._jacp, self._jacr = self.J[:3], self.J[3:]
        self._jdp, self._jdr = self._JdJ_full[:3], self._JdJ_full[3:6]
        self._JdJ_arm = self._JdJ_full[:, :n]
        self._BIG = np.zeros((g0 + 12 + n, n))
        self._BIG[g0 + 12 :] = np.eye(n)
        self._JdJ_n = self._BIG[g0 : g0 + 12]  # [J̇; J] (arm)
        self._GJdJ_n = self._BIG[: g0 + 12]
        self._JI_n = self._BIG[g0 + 6 :]
        self._Jn3 = self._BIG[g0 + 6 : g0 + 12, None, :]  # view (6, 1, n): J (arm)
        self._JT = self.J.T
        self._ev = np.zeros(12)  # [e (6); ẋ − ẋ_ref (6)]
        self._G = np.zeros((6, 12))  # [diag K, −diag D]
        self._G[:, :6] = np.diag(self.K)
        self._Gd = self._G.reshape(-1)[6::13]  # view: the −D diagonal
        self.F = np.zeros(6)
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
        self._Mqdd = np.zeros(nv)
        self._Mqdd_n = self._Mqdd[:n]
        self._feedforward = self.params.feedforward
        self._joint_damping = np.array(model.dof_damping[:n])
        self._tn = np.zeros(n)

    def _init_dynamics(self, nv: int) -> None:
        """Buffers of :meth:`update_dynamics`."""
        n = self.n
        self._X = np.zeros((6, nv))  # J M⁻¹
        self._A = np.zeros((6, 6))  # J M⁻¹ Jᵀ
        self._Adiag = self._A.reshape(-1)[::7]
        self._Y = np.zeros((6, nv))
        self._Yn = self._Y[:, :n]
        self._JTn = self.J[:, :n].T
        self._N = np.zeros((n, n))
        self._NT = self._N.T
        self._eye_n = np.eye(n)
        self._Mfull = np.zeros((nv, nv))
        self._Mdiag = self._Mfull.reshape(-1)[:: nv + 1][:n]
        self._KnDn = np.zeros((2, n, 1))  # [K_n; −D_n] as columns
        self._KnDn[0] = self.params.nullspace_stiffness_nm_per_rad
        self._dn = self._KnDn[1, :, 0]
        self._dn_scale = self._m2zeta_n * math.sqrt(self.params.nullspace_stiffness_nm_per_rad)
        self._D_scale = self._two_zeta * np.sqrt(self.K)  # D = 2 ζ √K √Λ_ii
        self.D = np.zeros(6)
        self.Lambda: np.ndarray = np.eye(6)
        """``Λ`` of the last :meth:`update_dynamics` (always this array, updated in place)."""

    def _init_reference(self, model: mujoco.MjModel) -> None:
        """The reference: one vector :attr:`_refv` whose slices are the setpoint quantities of
        :meth:`set_reference`, :meth:`interpolate_to`, :meth:`set_feedforward` and the
        linearised law, so that :meth:`set_tick` writes them all with one product."""
        n, nv = self.n, model.nv
        sizes = (
            ("ev2", 12), ("Uext", 2 * (2 * n + 1 + 12)), ("Kdx6", 6), ("x_ref", 3), ("dx", 3),
            ("xd_ref", 6), ("qd_ref", n), ("qdd", nv), ("Bqd", n), ("R_ref", 9), ("Mrot", 27),
        )  # fmt: skip
        self._ref_slices: dict[str, slice] = {}
        start = 0
        for name, size in sizes:
            self._ref_slices[name] = slice(start, start + size)
            start += size
        self._refv = np.zeros(start)
        v = {name: self._refv[sl] for name, sl in self._ref_slices.items()}
        self._ev2 = v["ev2"]  # [e(q0) (6); −ẋ_ref (6)] of the linearised law
        self._ev2_pos, self._ev2_rot = self._ev2[:3], self._ev2[3:6]
        # [W | U_J̇ | U_J] with W = [q_ref, −q̇_ref, 1; Δq, 0, 0] and (linearize)
        # U_J̇ = [0; h F], U_J = [u; K (Δx, 0) − h D J̇ q̇]: [c0; c1] = [W | U_J̇ | U_J] [Gᵀ; J̇; J].
        g0 = 2 * n + 1
        self._Uext = v["Uext"].reshape(2, g0 + 12)
        self._W2T = self._Uext[:, :g0]
        self._W2T[0, 2 * n] = 1.0
        self._u = self._Uext[0, g0 + 6 :]
        self._hF = self._Uext[1, g0 : g0 + 6]
        self._c1J = self._Uext[1, g0 + 6 :]
        self._Kdx6 = v["Kdx6"]  # [K Δx; 0]
        self._Kdx = self._Kdx6[:3]
        self.x_ref = v["x_ref"]
        self.dx = v["dx"]
        self.qd_ref = v["qd_ref"]
        self._qdd = v["qdd"]  # q̈_ref (nv; the sponge's entry stays 0)
        self._Bqd = v["Bqd"]
        self._R9 = v["R_ref"]
        self.R_ref = self._R9.reshape(3, 3)
        self.R_ref[...] = np.eye(3)
        self._Mrot27 = v["Mrot"]
        self._Mrot = self._Mrot27.reshape(3, 9)
        self.xd_ref = v["xd_ref"]
        self._xd_neg = self._ev2[6:]
        self.q_ref = self._W2T[0, :n]
        self._qd_neg = self._W2T[0, n : 2 * n]
        self.dq = self._W2T[1, :n]
        self._Kp = np.array(self.K[:3])
        self._interp = False
        self._tick_maps: dict[tuple[int, int, bool], tuple[np.ndarray, np.ndarray]] = {}
        self._tick_buf = np.zeros((2, self._refv.size))

    def _init_linearized(self, model: mujoco.MjModel) -> None:
        """Buffers of :meth:`linearize` and :meth:`compute_linearized` (no allocation per tick)."""
        n = self.n
        # QN = [Qᵀ | NGsT]: Q = [−K J, −D J] (6 × 2n), NGsT = [−(Nᵀ K_n)ᵀ; (−Nᵀ D_n)ᵀ] (2n × n),
        # so that [Aᵀ; Bᵀ] = QN [J; I] (linearize).
        self._QN = np.zeros((2 * n, 6 + n))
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
        self._Coef = np.zeros((12, 2))
        self._Coef[6:, 0] = -self.K
        self._Coef_D = self._Coef[:, 1].reshape(2, 6)  # view: [−h D; −D]
        self._neg_h_1 = np.array([[-self._h], [-1.0]])
        self._negKD3 = self._Coef[6:].reshape(6, 2, 1)
        self._V2 = np.zeros((12, 2))  # [J̇; J] [q0, q̇0]
        self._W2 = np.zeros((12, 2))
        self._mhDJdqd, self._mKJq, self._mDJqd = self._W2[:6, 1], self._W2[6:, 0], self._W2[6:, 1]
        self._site_body = int(model.site_bodyid[self.site_id])
        self._PT = np.zeros((3 * n + 2, n))  # [Aᵀ; Bᵀ; I; c0ᵀ; c1ᵀ]
        self._PT[2 * n : 3 * n] = np.eye(n)
        self._PT_AB, self._PT_C = self._PT[: 2 * n], self._PT[3 * n :]
        self._i = 0
        self._steps = 0
        # MuJoCo clamps ctrl to ctrlrange itself when every actuator is ctrllimited.
        self._mujoco_clamps = bool(np.all(model.actuator_ctrllimited)) and not (
            model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL
        )

    # -- reference ---------------------------------------------------------------------------

    def set_reference(
        self,
        x_ref: np.ndarray,
        R_ref: np.ndarray,
        xd_ref: np.ndarray,
        q_ref: np.ndarray,
        qd_ref: np.ndarray,
    ) -> None:
        """Setpoint: TCP position (m), orientation (3 × 3), twist ``(v, ω)`` (world; m/s, rad/s),
        joint reference and its velocity for the posture term. Clears the interpolation."""
        self.x_ref[...] = x_ref
        self.R_ref[...] = R_ref
        _ORIENT_L.dot(self._R9, out=self._Mrot27)
        self.xd_ref[...] = xd_ref
        np.negative(xd_ref, out=self._xd_neg)
        self.q_ref[...] = q_ref
        self.qd_ref[...] = qd_ref
        np.negative(qd_ref, out=self._qd_neg)
        self._interp = False

    def set_feedforward(self, qdd_ref: np.ndarray, qd_ref: np.ndarray) -> None:
        """Reference joint acceleration and velocity of the arm: adds
        ``τ_ff = M q̈_ref + B q̇_ref`` (``M`` of the current state via ``mj_mulM``, ``B`` the joints'
        passive damping) to every following :meth:`compute` (if ``feedforward``)."""
        if not self._feedforward:
            return
        self._qdd[: self.n] = qdd_ref
        mujoco.mj_mulM(self.model, self.data, self._Mqdd, self._qdd)
        np.multiply(self._joint_damping, qd_ref, out=self._tff)
        self._tff += self._Mqdd_n

    def set_tick(self, pair: SetpointPair, steps: int, interpolate: bool = True) -> None:
        """The reference of one tick from the two setpoints of ``pair`` (its ``previous`` and
        ``latest``, one vector :attr:`~wiping.control.setpoint.SetpointPair.stacked`): with
        ``start = previous`` (``interpolate``) or ``latest``, the same as::

            set_reference(start.x, latest.R, latest.twist, start.q, latest.qd)
            interpolate_to(latest.x, latest.q, steps)          # if interpolate
            set_feedforward(latest.qdd, latest.qd)

        as one linear map ``r = L [previous; latest]`` of a constant ``L`` (per layout, ``steps``
        and mode) that writes every reference quantity (``x_ref``, ``R_ref``, its orientation
        map, ``ẋ_ref``, ``q_ref``, ``q̇_ref``, ``Δx``, ``Δq``, ``K Δx``, ``q̈_ref``, ``B q̇_ref``),
        plus ``mj_mulM`` for ``M q̈_ref``. Every row of ``L`` has at most two non-zeros, so it is
        applied as ``r = c₁ ∘ v[j₁] + c₂ ∘ v[j₂]`` (one gather, a product and a sum: a few kB
        instead of a dense matrix)."""
        index, coef = self._tick_terms(pair.layout, steps, interpolate)
        buf = self._tick_buf
        pair.stacked.take(index, out=buf, mode="clip")
        buf *= coef
        np.add(buf[0], buf[1], out=self._refv)
        if self._feedforward:
            mujoco.mj_mulM(self.model, self.data, self._Mqdd, self._qdd)
            np.add(self._Bqd, self._Mqdd_n, out=self._tff)
        self._interp = interpolate

    def _tick_terms(
        self, layout: SetpointLayout, steps: int, interpolate: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(index, coef)`` of :meth:`set_tick`'s map for this layout, ``steps`` and mode
        (made once, then cached)."""
        key = (layout.n, steps, interpolate)
        tm = self._tick_maps.get(key)
        if tm is None:
            tm = self._tick_maps[key] = _two_terms(self._tick_map(layout, steps, interpolate))
        return tm

    def _tick_map(self, layout: SetpointLayout, steps: int, interpolate: bool) -> np.ndarray:
        """``L`` of :meth:`set_tick`: rows the entries of :attr:`_refv`, columns the entries of
        ``[previous row; latest row]`` of a :class:`~wiping.control.setpoint.SetpointPair`."""
        n = self.n
        if layout.n != n:
            raise ConfigError(f"the setpoints have {layout.n} joints, the impedance {n}")
        size, f = layout.size, layout.slices()
        L = np.zeros((self._refv.size, 2 * size))
        base = int(self._refv.__array_interface__["data"][0])

        def put(dest: np.ndarray, src: str, new: bool, scale: np.ndarray | float = 1.0) -> None:
            """``dest`` (a 1-D view of ``_refv``) += ``scale`` × field ``src`` of a row."""
            start = (int(dest.__array_interface__["data"][0]) - base) // 8
            rows = start + dest.strides[0] // 8 * np.arange(dest.size)
            sl = f[src]
            L[rows, np.arange(sl.start, sl.stop) + (size if new else 0)] += scale

        inv = 1.0 / steps if interpolate else 0.0
        W = self._W2T
        put(self.xd_ref, "twist", True)
        put(self._xd_neg, "twist", True, -1.0)
        put(self.q_ref, "q", not interpolate)
        put(self._qd_neg, "qd", True, -1.0)
        put(W[0, 2 * n :], "one", True)
        for new, sign in ((True, inv), (False, -inv)):
            put(self.dq, "q", new, sign)
            put(self._Kdx, "x", new, sign * self._Kp)
            put(self.dx, "x", new, sign)
        put(self.x_ref, "x", not interpolate)
        put(self.qd_ref, "qd", True)
        put(self._qdd[:n], "qdd", True)
        put(self._Bqd, "qd", True, self._joint_damping)
        put(self._R9, "R", True)
        mrot = self._ref_slices["Mrot"]
        R = f["R"]
        L[mrot, R.start + size : R.stop + size] = _ORIENT_L
        return L

    def angular_velocity_from(self, R_prev: np.ndarray, dt: float, out: np.ndarray) -> None:
        """``ω ≈ ½ vee(R_ref R_prevᵀ − R_prev R_refᵀ) / dt`` (world): the twist that turned
        ``R_prev`` into the current ``R_ref`` in ``dt``."""
        np.dot(self._Mrot, np.ravel(R_prev), out=out)
        out /= dt

    def interpolate_to(self, x_end: np.ndarray, q_end: np.ndarray, steps: int) -> None:
        """Move ``x_ref`` and ``q_ref`` linearly toward ``x_end``, ``q_end``: each :meth:`compute`
        call uses the current setpoint and then advances it by ``1/steps`` of the way, so the
        ``i``-th of ``steps`` calls (from 0) sees ``x_ref + i/steps (x_end − x_ref)`` (``x_end`` is
        the setpoint at the state time ``steps`` calls later)."""
        inv = 1.0 / steps
        np.subtract(x_end, self.x_ref, out=self.dx)
        self.dx *= inv
        np.subtract(q_end, self.q_ref, out=self.dq)
        self.dq *= inv
        np.multiply(self._Kp, self.dx, out=self._Kdx)
        self._interp = True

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
        Lam = _inv(A, self.Lambda)  # in place: a compiled loop holds the buffer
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
        if self._interp:  # the setpoint of the next step (state time + one step)
            x_ref += dx
            q_ref += dq
        return ctrl

    # -- the linearised law ------------------------------------------------------------------

    def _resize_steps(self, steps: int) -> None:
        """One input row ``[q; q̇; b; 1; i]`` per physics step of a tick of ``steps``."""
        n = self.n
        self._steps = steps
        self._rows = np.zeros((steps, 3 * n + 2))
        self._rows[:, 3 * n] = 1.0
        self._rows[:, 3 * n + 1] = np.arange(steps)
        self._row = [self._rows[i] for i in range(steps)]
        self._row_in = [self._rows[i, : 3 * n] for i in range(steps)]
        self._row_parts = [(r[:n], r[n : 2 * n], r[2 * n : 3 * n]) for r in self._row_in]
        self._q0qd0 = self._rows[0, : 2 * n].reshape(2, n).T  # view (n × 2): [q0, q̇0]
        g = self._gather
        self._gather_idx: np.ndarray = np.zeros(0, dtype=np.intp) if g is None else g[1]
        take: Callable[..., np.ndarray] | None = None if g is None else g[0].take
        self._step_calls = [(take, self._row_in[i], self._row[i].dot) for i in range(steps)]

    def linearized_buffers(self, steps: int) -> dict[str, np.ndarray] | None:
        """The buffers :meth:`linearize` and :meth:`compute_linearized` work on, by name, for a
        compiled loop that does the same (:mod:`wiping.cell.physics_loop`), with ``rows``
        sized for ticks of ``steps`` physics steps; they stay valid while the ticks keep
        ``steps``. ``None`` when the state is copied array by array
        (:func:`~wiping.control.gather.gather_index`) or MuJoCo does not clamp ``ctrl`` itself.
        """
        if self._gather is None or not self._mujoco_clamps:
            return None
        if steps != self._steps:
            self._resize_steps(steps)
        return {
            "jdj": self._JdJ_full, "big": self._BIG, "qn": self._QN, "coef": self._Coef,
            "mrot": self._Mrot, "xmat": self._xmat, "x_ref": self.x_ref, "xpos": self._xpos,
            "ev2": self._ev2, "g": self._G, "uext": self._Uext, "kdx6": self._Kdx6, "f": self.F,
            "pt": self._PT, "rows": self._rows, "span_law": self._gather[0],
            "index_law": self._gather[1], "ctrl": self._ctrl,
        }  # fmt: skip

    def dynamics_buffers(self) -> dict[str, np.ndarray] | None:
        """The buffers :meth:`update_dynamics` works on, by name, for a compiled loop that does
        the same (:mod:`wiping.cell.physics_loop`); ``None`` with the pseudo-inverse
        projector (which solves a linear system the loop does not)."""
        if not self._dynamic:
            return None
        return {
            "x_minv": self._X, "a6": self._A, "lam": self.Lambda, "d_scale": self._D_scale,
            "d6": self.D, "y": self._Y, "n_t": self._N, "mfull": self._Mfull, "kndn": self._KnDn,
        }  # fmt: skip

    def tick_buffers(
        self, pair: SetpointPair, steps: int, interpolate: bool
    ) -> dict[str, np.ndarray]:
        """The buffers :meth:`set_tick` works on for ticks of ``steps`` physics steps from
        ``pair`` (in the mode ``interpolate``), by name, for a compiled loop that does the same
        (:mod:`wiping.cell.physics_loop`); valid as long as ``pair`` lives."""
        index, coef = self._tick_terms(pair.layout, steps, interpolate)
        return {
            "stacked": pair.stacked, "tick_index": index, "tick_coef": coef, "refv": self._refv,
            "mqdd": self._Mqdd, "qdd": self._qdd, "bqd": self._Bqd, "tff": self._tff,
        }  # fmt: skip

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

        Call it where :meth:`compute` would run first (after ``mj_step1``), after
        :meth:`set_reference`, :meth:`interpolate_to`, :meth:`set_feedforward` and any
        :meth:`update_dynamics` of the tick. With ``q0`` the arm's configuration now, ``J`` its
        site Jacobian (arm columns) and ``e0 = e(q0)`` the pose error, the law of the ``i``-th
        call (from 0) is taken with ``J`` fixed, ``e(q) ≈ e0 − J (q − q0)`` and the setpoint
        ``x_ref + i Δx``, ``q_ref + i Δq``::

            τ_i = clip(A q + B q̇ + c0 + i c1 + b(q, q̇))          b = qfrc_bias of that step
            A   = −Jᵀ K J − Nᵀ K_n                              B = −Jᵀ D J − Nᵀ D_n
            c0  = Jᵀ (K e0 + D ẋ_ref + K J q0) + Nᵀ (K_n q_ref + D_n q̇_ref) + τ_ff
            c1  = Jᵀ K (Δx, 0) + Nᵀ K_n Δq

        ``τ_0`` is the exact law at ``q0``. ``J`` held over the tick errs by ``J(q_i) − J(q0) ≈
        i h J̇`` (``h`` the physics step) in the damping term ``D J q̇`` and in ``Jᵀ F``; that first
        order in time is added to ``c1`` from ``J̇`` (``mj_jacDot``), ``q̇0`` and the wrench
        ``F0 = K e0 − D (J q̇0 − ẋ_ref)`` of this state::

            c1 += h (J̇ᵀ F0 − Jᵀ D J̇ q̇0)

        What remains is of second order in the time since ``q0`` (the curvature of ``e``, the
        change of ``J̇``, ``F`` and ``q̇``), plus, for the orientation, the orientation error times
        the motion: the small-angle error's exact derivative is ``−½ (tr E − E) J_r`` with
        ``E = R_ref Rᵀ``, which is ``−J_r`` at ``E = I``.

        Stored as ``Pᵀ = [Aᵀ; Bᵀ; I; (c0 + i c1)ᵀ ...]``, so that ``τ_i = Pᵀᵀ [q; q̇; b; u_i]``
        (``u_i`` the ``i``-th unit vector) is one product: ``[Aᵀ; Bᵀ] = [−K J, −D J]ᵀ J +
        [−(Nᵀ K_n)ᵀ; (−Nᵀ D_n)ᵀ]`` and ``[c0ᵀ; c1ᵀ] = U J + W Gᵀ``, with ``U``'s rows
        ``K e0 + D ẋ_ref + K J q0`` and ``K (Δx, 0)``, ``W``'s rows ``(q_ref, −q̇_ref, 1)`` and
        ``(Δq, 0, 0)`` and ``G = [Nᵀ K_n, −Nᵀ D_n, τ_ff]``. Also sets :attr:`F` to ``F0``.
        """
        if steps != self._steps:
            self._resize_steps(steps)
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
        return ctrl
