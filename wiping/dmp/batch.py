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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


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
