"""The Cartesian impedance law in physical units: its gains and its terms as functions.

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

:class:`~wiping.control.impedance.CartesianImpedance` evaluates it on a MuJoCo model; the
functions here are the terms by their definitions, which it is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from wiping.errors import ConfigError
from wiping.util.validation import check_choice, check_range, check_vector

PROJECTORS: tuple[str, ...] = ("dynamic", "pseudoinverse")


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


def damping_from_ratio(
    stiffness: np.ndarray, inertia_diag: np.ndarray, zeta: np.ndarray
) -> np.ndarray:
    """``D_i = 2 ζ_i √(K_i Λ_ii)`` (critically damped per axis for ζ = 1)."""
    return cast(np.ndarray, 2.0 * zeta * np.sqrt(np.maximum(stiffness * inertia_diag, 0.0)))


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
        return cast(np.ndarray, np.eye(nv) - J.T @ (Lambda @ JMinv))
    JJt = J @ J.T
    JJt.flat[:: JJt.shape[0] + 1] += reg
    return cast(np.ndarray, np.eye(nv) - J.T @ np.linalg.solve(JJt, J))
