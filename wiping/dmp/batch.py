"""Fitting in one batch: the weights of eq. (3) from a whole demonstration at once.

Every sample k of a demonstration gives the forcing target of eq. (6) (:func:`forcing_target`)::

    (6)  f_targ,k = ÿ_k/Ω² − αz ( βz (g − y_k) − ẏ_k/Ω )

and the weights follow from the targets and the activations Γik = Γi(φk) of eq. (4) by one of
the closed forms

- :func:`batch_lwr`: locally weighted regression, wi = Σk Γik f_k / (r Σk Γik), the fixed point
  of the online RLS (6)–(9) with λ = 1;
- :func:`batch_ls`: global least squares of eq. (3) on the samples (no smoothing bias);
- :func:`batch_rls`: what K steps of the online RLS with forgetting λ hold
  (:class:`~wiping.dmp.rls.KernelRLS`), the reference the recursion is checked against.

Equivalence with batch weighted least squares: the recursion minimises, for every kernel,
``λ^K (wi − wi(0))² / Pi(0) + Σk λ^(K−k) Γi(φk) (f_k − r wi)²``, so after K samples

    wi = ( λ^K wi(0) / Pi(0) + r Σk λ^(K−k) Γik f_k ) / ( λ^K / Pi(0) + r² Σk λ^(K−k) Γik )
    Pi = 1 / ( λ^K / Pi(0) + r² Σk λ^(K−k) Γik )

as long as the floor and ceiling on P are not reached (:func:`batch_rls`). With λ = 1 and
no prior this is plain locally weighted regression (:func:`batch_lwr`).

:func:`fit_demonstration` (behind
:meth:`PeriodicDMP.fit_batch <wiping.dmp.primitive.PeriodicDMP.fit_batch>`) fits a DMP to a
demonstration sampled over whole periods through the DMP's public interface:
:func:`check_demonstration` checks the samples, :func:`fit_numbers` computes the fit without
changing anything, and :class:`BatchFit` is what the caller is told.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wiping.dmp.derivatives import METHODS as DERIVATIVE_METHODS
from wiping.dmp.derivatives import periodic_derivatives
from wiping.dmp.kernels import activations
from wiping.dmp.params import DMPParams
from wiping.errors import ConfigError
from wiping.util.validation import check_choice, check_int, check_vector

if TYPE_CHECKING:
    from wiping.dmp.primitive import PeriodicDMP

FloatArray = NDArray[np.float64]
FitMethod = Literal["lwr", "ls"]
# the demonstration's sane ranges: t in seconds, sampled at 1 GHz at most; positions (m, rad)
_T_LIMIT = 1e12
_DT_MIN = 1e-9
_Y_LIMIT = 1e100


def forcing_target(
    y_ref: FloatArray,
    yd_ref: FloatArray,
    ydd_ref: FloatArray,
    goal: FloatArray,
    omega: float,
    alpha_z: float,
    beta_z: float,
) -> FloatArray:
    """f_targ of eq. (6), elementwise.

    Args:
        y_ref: reference position (any shape broadcastable with the others).
        yd_ref: reference velocity.
        ydd_ref: reference acceleration.
        goal: g.
        omega: Ω (rad/s), > 0.
        alpha_z: αz of eq. (1).
        beta_z: βz of eq. (1).

    Returns:
        ÿ_ref/Ω² − αz (βz (g − y_ref) − ẏ_ref/Ω), broadcast over the arguments.
    """
    return np.asarray(
        ydd_ref / omega**2 - alpha_z * (beta_z * (goal - y_ref) - yd_ref / omega), dtype=float
    )


def batch_rls(
    gammas: FloatArray,
    targets: FloatArray,
    r: float,
    p_init: float,
    forgetting: float = 1.0,
    w_init: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The closed-form result of K steps of :meth:`~wiping.dmp.rls.KernelRLS.learn` with λ (no
    floor/ceiling).

    Valid as long as neither the floor nor the ceiling on P is reached.

    Args:
        gammas: Γ(φk), shape (K, N), in the order the samples were learned.
        targets: f_targ,k, shape (K, n_dofs).
        r: amplitude.
        p_init: Pi(0), the prior variance (prior precision 1/p_init).
        forgetting: λ.
        w_init: wi(0), shape (n_dofs, N); zeros if ``None``.

    Returns:
        (weights (n_dofs, N), P (N,)) — P is the same for every DOF.
    """
    g = np.asarray(gammas, dtype=float)
    f = np.asarray(targets, dtype=float)
    k = g.shape[0]
    discount = forgetting ** np.arange(k - 1, -1, -1, dtype=float)  # λ^(K−k), k = 1..K
    gd = g * discount[:, None]
    prior = forgetting**k / p_init
    precision = prior + r * r * gd.sum(axis=0)  # (N,)
    rhs = r * (f.T @ gd)  # (n_dofs, N)
    if w_init is not None:
        rhs = rhs + prior * np.asarray(w_init, dtype=float)
    return rhs / precision, 1.0 / precision


def batch_lwr(gammas: FloatArray, targets: FloatArray, r: float) -> FloatArray:
    """Locally weighted regression wi = Σk Γik f_k / (r Σk Γik).

    Args:
        gammas: Γ(φk), shape (K, N).
        targets: f_targ,k, shape (K, n_dofs).
        r: amplitude.

    Returns:
        The weights, shape (n_dofs, N).
    """
    g = np.asarray(gammas, dtype=float)
    f = np.asarray(targets, dtype=float)
    return np.asarray((f.T @ g) / (r * g.sum(axis=0)))


def batch_ls(gammas: FloatArray, targets: FloatArray, r: float) -> FloatArray:
    """Global least squares: w minimising Σk (f_k − r Σi ψik wi)², ψik = Γik / Σj Γjk.

    This is the regression eq. (3) is evaluated with, so the reproduced forcing term is the
    best the N kernels can do (no smoothing bias).

    Args:
        gammas: Γ(φk), shape (K, N).
        targets: f_targ,k, shape (K, n_dofs).
        r: amplitude.

    Returns:
        The weights, shape (n_dofs, N).
    """
    g = np.asarray(gammas, dtype=float)
    f = np.asarray(targets, dtype=float)
    psi = r * g / g.sum(axis=1, keepdims=True)
    sol, *_ = np.linalg.lstsq(psi, f, rcond=None)
    return np.asarray(sol.T)


# ------------------------------------------------------------------ fit of a demonstration
@dataclass(frozen=True)
class BatchFit:
    """What :meth:`PeriodicDMP.fit_batch <wiping.dmp.primitive.PeriodicDMP.fit_batch>` found.

    Attributes:
        omega: Ω of the demonstration, 2π n_periods / (K dt) (rad/s).
        period: its period T = 2π/Ω (s).
        dt: the sample interval (s).
        residual_rms: per DOF, RMS over the samples of f(φk) − f_targ,k (forcing units).
    """

    omega: float
    period: float
    dt: float
    residual_rms: FloatArray


class Demonstration(NamedTuple):
    """The samples of a demonstration, checked (:func:`check_demonstration`)."""

    t: FloatArray
    """Sample times, shape (K,), uniform (s)."""
    y: FloatArray
    """Positions, shape (K, n_dofs)."""
    dt: float
    """The sample interval (s)."""
    n_periods: int
    """Whole periods in the record."""

    @property
    def period(self) -> float:
        """T = K dt / n_periods (s)."""
        return self.t.size * self.dt / self.n_periods

    @property
    def omega(self) -> float:
        """Ω = 2π / T (rad/s)."""
        return 2.0 * math.pi / self.period


class FitNumbers(NamedTuple):
    """The numbers of a batch fit (:func:`fit_numbers`), all finite."""

    goal: FloatArray
    """g the targets were computed with."""
    weights: FloatArray
    """w, shape (n_dofs, N)."""
    P: FloatArray
    """The covariances, shape (n_dofs, N), within [p_min, p_max]."""
    residual_rms: FloatArray
    """Per DOF, RMS of f(φk) − f_targ,k."""
    z0: FloatArray
    """z = ẏ/Ω at the first sample."""


def fit_demonstration(
    dmp: PeriodicDMP,
    t: ArrayLike,
    y_demo: ArrayLike,
    *,
    n_periods: int = 1,
    method: FitMethod | str = "lwr",
    derivative: str = "fft",
    set_goal: bool = False,
    reset_state: bool = True,
    update_omega: bool = True,
) -> BatchFit:
    """Fit all DOFs of ``dmp`` to a demonstration sampled in time over whole periods.

    The samples ``t`` (K,) must be uniform, covering ``n_periods`` periods without
    repeating the first sample at the end, so the period is T = K dt / n_periods and
    Ω = 2π/T. Velocities and accelerations are estimated as those of a periodic signal
    (:func:`~wiping.dmp.derivatives.periodic_derivatives`: no artefacts at the wrap).
    Sample k gets the phase φk = φ + Ω (tk − t0), φ the DMP's current phase; the target
    f_targ,k follows from eq. (6) and the weights from

    - ``method="lwr"``: locally weighted regression, wi = Σk Γik f_k / (r Σk Γik) — the
      fixed point of the online RLS (6)–(9) with λ = 1 (:func:`batch_lwr`);
    - ``method="ls"``: global least squares of eq. (3) on the samples (no smoothing
      bias; :func:`batch_ls`).

    P becomes 1 / (1/p_init + r² Σk Γik) (clipped), what RLS with λ = 1 would hold after
    the demonstration, so online learning or adaptation can continue from the fit.

    Args:
        dmp: the DMP (:meth:`PeriodicDMP.fit_batch
            <wiping.dmp.primitive.PeriodicDMP.fit_batch>` passes itself), changed through its
            public interface.
        t: sample times (s), shape (K,), K >= 5, within ±1e12 s, spaced by at least
            1e-9 s.
        y_demo: positions, shape (K, n_dofs) (or (K,) for one DOF), within ±1e100.
        n_periods: number of whole periods in the record, at most K/2 (at least two
            samples per period).
        method: "lwr" or "ls".
        derivative: "fft" (spectral) or "central" (4th-order periodic differences).
        set_goal: set g to the mean of the demonstration first.
        reset_state: put y, z on the demonstration's first sample (at the current φ).
        update_omega: set the phase source's Ω to the demonstration's.

    Returns:
        :class:`BatchFit` (Ω, period, dt, residual of the forcing fit).

    Raises:
        ConfigError: one line naming the argument, for inputs out of these ranges, not
            real numbers, not uniformly spaced, a kernel that no sample reaches, or a fit
            that would not be finite (e.g. overflow with a tiny amplitude r). The DMP is
            changed only when the fit succeeds.
    """
    check_choice("method", method, ("lwr", "ls"))
    check_choice("derivative", derivative, DERIVATIVE_METHODS)
    demo = check_demonstration(t, y_demo, dmp.n_dofs, n_periods)
    omega = demo.omega
    src = dmp.phase_source
    if update_omega:
        src.check_omega(omega)  # before anything changes (an oscillator's bounds)
    fit = fit_numbers(
        dmp.params, demo, dmp.amplitude, dmp.goal, src.phase, method, derivative, set_goal
    )
    if fit is None:
        y_far = float(demo.y.flat[np.argmax(np.abs(demo.y))])
        raise ConfigError(
            f"y_demo cannot be fitted: the fit overflows (max |y_demo| = {abs(y_far):g}, "
            f"dt = {demo.dt:g} s, amplitude r = {dmp.amplitude:g})"
        )
    if set_goal:
        dmp.goal = fit.goal
    dmp.set_weights(fit.weights, fit.P)
    if update_omega:
        src.omega = omega
    if reset_state:
        dmp.reset_state(demo.y[0], fit.z0)
    return BatchFit(omega=omega, period=demo.period, dt=demo.dt, residual_rms=fit.residual_rms)


def fit_numbers(
    params: DMPParams,
    demo: Demonstration,
    r: float,
    goal: FloatArray,
    phase: float,
    method: str,
    derivative: str,
    set_goal: bool,
) -> FitNumbers | None:
    """The numbers of :func:`fit_demonstration`, or ``None`` when one of them would not be
    finite.

    Args:
        params: the DMP's configuration.
        demo: the samples.
        r: the amplitude of eq. (3).
        goal: g (unused with ``set_goal``, which takes the demonstration's mean).
        phase: φ of the first sample.
        method: "lwr" or "ls".
        derivative: how ẏ, ÿ are estimated (:func:`~wiping.dmp.derivatives.periodic_derivatives`).
        set_goal: fit about the demonstration's mean instead of ``goal``.

    Raises:
        ConfigError: a kernel that no sample reaches.
    """
    ts, y, dt, omega = demo.t, demo.y, demo.dt, demo.omega
    with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
        try:
            yd, ydd = periodic_derivatives(y, dt, derivative)
            if set_goal:
                goal = check_vector("goal", y.mean(axis=0), y.shape[1])
            phases = phase + omega * (ts - ts[0])
            gam = activations(phases, params.n_kernels, params.width)
            seen = gam.sum(axis=0)
            if not np.all(seen > 0.0):  # Σk Γik = 0: eq. (3) would divide 0 by 0
                i = int(np.argmin(seen > 0.0))
                raise ConfigError(
                    f"t must sample every kernel: kernel {i + 1} of {params.n_kernels} is never "
                    "active (use more samples or wider kernels)"
                )
            f = forcing_target(y, yd, ydd, goal, omega, params.alpha_z, params.beta)
            w = batch_lwr(gam, f, r) if method == "lwr" else batch_ls(gam, f, r)
            precision = 1.0 / params.p_init + r * r * seen
            p_new = np.clip(1.0 / precision, params.p_min, params.p_ceiling)
            recon = r * (gam @ w.T) / gam.sum(axis=1, keepdims=True)
            residual = np.sqrt(np.mean((recon - f) ** 2, axis=0))
            z0 = yd[0] / omega
        except FloatingPointError:
            return None
    if not all(np.all(np.isfinite(a)) for a in (w, p_new, residual, z0)):
        return None
    return FitNumbers(goal, w, np.broadcast_to(p_new, w.shape), residual, z0)


def check_demonstration(
    t: ArrayLike, y_demo: ArrayLike, n_dofs: int, n_periods: int
) -> Demonstration:
    """The checks of :func:`fit_demonstration` on its samples: ``t`` (K,) uniform and ``y``
    (K, n_dofs), or a one-line :class:`~wiping.errors.ConfigError`."""
    ts = _real_array("t", t).reshape(-1)
    k = ts.size
    if k < 5:
        raise ConfigError(f"t must have at least 5 samples, got {k}")
    periods = check_int("n_periods", n_periods, 1, k // 2)  # >= 2 samples per period
    if not np.all(np.isfinite(ts)):
        raise ConfigError("t must be finite")
    t_far = float(ts[np.argmax(np.abs(ts))])
    if abs(t_far) > _T_LIMIT:
        raise ConfigError(f"t must lie in [{-_T_LIMIT:g}, {_T_LIMIT:g}] s, got {t_far:g}")
    diffs = np.diff(ts)
    dt = float((ts[-1] - ts[0]) / (k - 1))
    if dt <= 0.0 or np.any(diffs <= 0.0):
        raise ConfigError("t must be strictly increasing")
    if dt < _DT_MIN:
        raise ConfigError(f"t must be spaced by at least {_DT_MIN:g} s, got dt = {dt:g}")
    if float(np.max(np.abs(diffs - dt))) > 1e-6 * dt:
        raise ConfigError("t must be uniformly spaced")
    y = _real_array("y_demo", y_demo)
    if y.ndim == 1 and n_dofs == 1:
        y = y.reshape(-1, 1)
    if y.shape != (k, n_dofs):
        raise ConfigError(f"y_demo must have shape ({k}, {n_dofs}), got {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ConfigError("y_demo must be finite")
    y_far = float(y.flat[np.argmax(np.abs(y))])
    if abs(y_far) > _Y_LIMIT:
        raise ConfigError(f"y_demo must lie in [{-_Y_LIMIT:g}, {_Y_LIMIT:g}], got {y_far:g}")
    return Demonstration(ts, y, dt, periods)


def _real_array(name: str, value: ArrayLike) -> FloatArray:
    """``value`` as a float64 array if it holds real numbers (no bools, strings, complex)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged nesting
        raise ConfigError(f"{name} must be an array of real numbers") from None
    if arr.dtype.kind not in "iuf":
        raise ConfigError(f"{name} must be an array of real numbers")
    return np.asarray(arr, dtype=np.float64)
