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

from dataclasses import dataclass

import mujoco
import numpy as np

from wiping._validation import check_choice, check_range, check_vector
from wiping.errors import ConfigError, ModelError

PROJECTORS: tuple[str, ...] = ("dynamic", "pseudoinverse")

# Index pairs of the vee of the skew part of E = R_ref Rᵀ: e_i = ½ (E[a_i, b_i] − E[b_i, a_i]).
_VEE_A = np.array([2, 0, 1])
_VEE_B = np.array([1, 2, 0])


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


def orientation_error_map(R_ref: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``M`` (3 × 9) with ``M @ vec(R) = ½ vee(R_ref Rᵀ − R R_refᵀ)`` (``vec`` row-major).

    ``E = R_ref Rᵀ`` has ``E_ab = Σ_l R_ref[a, l] R[b, l]``, which is linear in ``vec(R)``; the
    error is ``sin θ · axis`` of the rotation from ``R`` to ``R_ref`` (world frame), ≈ ``θ · axis``.
    ``M`` is itself linear in ``vec(R_ref)``: ``vec(M) = L vec(R_ref)`` with a constant ``L``.
    """
    res = np.zeros((3, 9)) if out is None else out
    np.dot(_ORIENT_L, np.ravel(R_ref), out=res.reshape(27))
    return res


def _orientation_l() -> np.ndarray:
    """The constant ``L`` (27 × 9) of :func:`orientation_error_map`."""
    L4 = np.zeros((3, 3, 3, 9))  # (component i, block b, column l) x vec(R_ref)
    for i in range(3):
        a, b = int(_VEE_A[i]), int(_VEE_B[i])
        for col in range(3):
            L4[i, b, col, 3 * a + col] += 0.5  # +½ R_ref[a, l] R[b, l]
            L4[i, a, col, 3 * b + col] -= 0.5  # −½ R_ref[b, l] R[a, l]
    L = L4.reshape(27, 9)
    L.setflags(write=False)
    return L


_ORIENT_L = _orientation_l()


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
        # Per-step buffers.
        self.J = np.zeros((6, nv))  # world-aligned site Jacobian [jacp; jacr]
        self._jacp, self._jacr = self.J[:3], self.J[3:]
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
        self._NG = np.zeros((n, 2 * n + 1))  # [Nᵀ diag K_n, −Nᵀ diag D_n, τ_ff] (arm block)
        self._NGq, self._NGqd = self._NG[:, :n], self._NG[:, n : 2 * n]
        self._tff = self._NG[:, 2 * n]  # view: the feedforward column
        self._qdd = np.zeros(nv)
        self._Mqdd = np.zeros(nv)
        self._feedforward = params.feedforward
        self._joint_damping = np.array(model.dof_damping[:n])
        self._tn = np.zeros(n)
        # Per-tick buffers.
        self._X = np.zeros((6, nv))  # J M⁻¹
        self._A = np.zeros((6, 6))  # J M⁻¹ Jᵀ
        self._Adiag = self._A.reshape(-1)[::7]
        self._Y = np.zeros((6, nv))
        self._Yn = self._Y[:, :n]
        self._JTn = self.J[:, :n].T
        self._N = np.zeros((n, n))
        self._Ndiag = self._N.reshape(-1)[:: n + 1]
        self._Mfull = np.zeros((nv, nv))
        self._Mdiag = self._Mfull.reshape(-1)[:: nv + 1][:n]
        self._dn = np.zeros(n)
        self.D = np.zeros(6)
        self.Lambda: np.ndarray = np.eye(6)
        # Reference.
        self.x_ref = np.zeros(3)
        self.R_ref = np.eye(3)
        self._R9 = self.R_ref.reshape(9)
        self.xd_ref = np.zeros(6)
        self.q_ref = np.zeros(n)
        self.qd_ref = np.zeros(n)
        self._Mrot = np.zeros((3, 9))
        self._Mrot27 = self._Mrot.reshape(27)
        self.dx = np.zeros(3)
        self.dq = np.zeros(n)
        self._interp = False
        # Views into MjData (fixed buffers for the lifetime of ``data``).
        xpos = data.site_xpos[self.site_id]
        xmat = data.site_xmat[self.site_id]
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
        np.copyto(self.x_ref, x_ref)
        np.copyto(self.R_ref, R_ref)
        np.dot(_ORIENT_L, self._R9, out=self._Mrot27)
        np.copyto(self.xd_ref, xd_ref)
        np.copyto(self.q_ref, q_ref)
        np.copyto(self.qd_ref, qd_ref)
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
        self._tff += self._Mqdd[: self.n]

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
        self._interp = True

    # -- slowly varying terms ----------------------------------------------------------------

    def update_dynamics(self) -> None:
        """Recompute ``Λ``, ``D``, ``Nᵀ`` and ``D_n`` at the current state.

        Needs the kinematics and mass-matrix factorisation of the current state (after ``mj_step1``
        or ``mj_forward``). Same results as :func:`task_inertia`, :func:`damping_from_ratio` and
        :func:`nullspace_projector_t`, without allocating the intermediate products.
        """
        m, d = self.model, self.data
        J, X, A, Y, N = self.J, self._X, self._A, self._Y, self._N
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.site_id)
        mujoco.mj_solveM(m, d, X, J)  # rows of J M⁻¹ (M symmetric)
        np.dot(X, self._JT, out=A)
        self._Adiag += self._reg
        Lam: np.ndarray = np.linalg.inv(A)
        self.Lambda = Lam
        D = self.D
        np.multiply(self.K, np.diagonal(Lam), out=D)
        np.sqrt(D, out=D)
        D *= self._two_zeta
        np.negative(D, out=self._Gd)
        # Arm block of Nᵀ: I − Jᵀ Λ J M⁻¹ (dynamic) or I − Jᵀ (J Jᵀ)⁻¹ J (pseudo-inverse).
        if self._dynamic:
            np.dot(Lam, X, out=Y)
        else:
            JJt = J @ self._JT
            JJt.flat[::7] += self._reg
            Y[:] = np.linalg.solve(JJt, J)
        np.dot(self._JTn, self._Yn, out=N)
        np.negative(N, out=N)
        self._Ndiag += 1.0
        mujoco.mj_fullM(m, d, self._Mfull)
        dn = self._dn
        np.multiply(self._kn, self._Mdiag, out=dn)
        np.sqrt(dn, out=dn)
        dn *= self._m2zeta_n  # −D_n
        np.multiply(N, self._kn, out=self._NGq)
        np.multiply(N, dn, out=self._NGqd)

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
