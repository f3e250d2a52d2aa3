"""Online learning of a periodic DMP's weights, every DOF by its mode: eqs. (6)–(9), (7b).

Every DOF of a :class:`~wiping.dmp.primitive.PeriodicDMP` is in one of three modes (a new DMP
starts with every DOF in ``"learn"``):

- ``"learn"``: a reference (y_ref, ẏ_ref, ÿ_ref) sampled at the current phase φ is learned by
  recursive least squares per kernel with forgetting λ (:class:`~wiping.dmp.rls.KernelRLS`)::

      (6)  f_targ = ÿ_ref/Ω² − αz ( βz (g − y_ref) − ẏ_ref/Ω )
      (8)  Pi ← ( Pi − Γi Pi² r² / (λ + Γi Pi r²) ) / λ,   then clipped to [p_min, p_max]
      (7)  wi ← wi + Γi Pi r e
      (9)  e  = f_targ − wi r          (9g, ``learning_error="global"``: e = f_targ − f(φ))

- ``"adapt"``: an external error e per DOF, the same for every kernel (the Direct (14), Diff (16)
  and coaching (17) laws), enters eqs. (7)–(8); an error footprint spreads it over a wider window
  of kernels (eq. (7b), :meth:`OnlineLearner.set_error_footprint`);
- ``"repeat"``: the weights are frozen.

:class:`OnlineLearner` computes the inputs of the recursion (f_targ / r or e / r per DOF, Γ r² in
the rows of the DOFs an update touches) in preallocated buffers and hands them to the RLS, so
that an update allocates nothing.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wiping.dmp import rls
from wiping.dmp.inputs import DofVectors
from wiping.dmp.kernels import KernelBank
from wiping.dmp.params import DMPParams
from wiping.errors import ConfigError
from wiping.util.validation import check_choice, check_int, check_range, check_vector

FloatArray = NDArray[np.float64]
Mode = Literal["learn", "adapt", "repeat"]
MODES: tuple[str, ...] = ("learn", "adapt", "repeat")
"""The modes of a DOF (module docstring)."""


class OnlineLearner:
    """The online updates of the weights of every DOF by its mode (module docstring).

    Works in place on the weights and covariances of a DMP, with the kernels evaluated by the
    DMP's kernel bank at the phase of each update. The DMP's public methods of the same names
    (:meth:`~wiping.dmp.primitive.PeriodicDMP.learn_from_reference`, ...) call these with its
    current φ and Ω.

    Args:
        params: the DMP's configuration.
        weights_and_ones: (n_dofs + 1, N): rows 0..n−1 the weights w (updated in place), row n
            ones, so that one product gives Σ Γ w per DOF and Σ Γ (eq. (9g)).
        P: the covariances, (n_dofs, N), C-contiguous, updated in place.
        bank: the DMP's kernel bank.
        goal_term: αz βz g per DOF, kept current by the DMP (:meth:`goal_changed` after it
            writes it).
        r: the amplitude r of eq. (3).

    Attributes:
        rls: the recursion (7)–(9) on these weights and covariances (call its
            :meth:`~wiping.dmp.rls.KernelRLS.reset_bounds` after writing P from outside).
    """

    def __init__(
        self,
        params: DMPParams,
        weights_and_ones: FloatArray,
        P: FloatArray,
        bank: KernelBank,
        goal_term: FloatArray,
        r: float,
    ) -> None:
        n, nk = P.shape
        self._params = params
        self._n = n
        self._shape = (n,)
        self._wa = weights_and_ones
        self._w = weights_and_ones[:n]
        self._P = P
        self._bank = bank
        self._kg = goal_term
        self._alpha = params.alpha_z
        self._k = params.stiffness
        self._global = params.learning_error == "global"
        self._r = r
        self.rls = rls.KernelRLS(self._w, P, params.forgetting, params.p_min, params.p_ceiling, r)
        self._inputs = DofVectors(n)
        self._inv_r0 = np.array(1.0 / r)  # 0-d
        self._s0 = np.zeros(())  # 0-d scratch for dot products
        self._sc0 = np.zeros(())  # 0-d scratch for a scale factor
        self._fa = np.zeros(n + 1)  # Σ Γ w per DOF, then Σ Γ
        self._fa_head = self._fa[:n]
        # eq. (6) / r as one product: coef @ [ÿ_ref; y_ref; ẏ_ref; αz βz g / r]
        self._ref = np.zeros((4, n))
        self._ref_rows = (self._ref[0], self._ref[1], self._ref[2])
        self._coef = np.zeros(4)
        self._coef_omega = math.nan
        self._t = np.zeros(n)  # f_targ / r (or e / r) per DOF
        self._tmp = np.zeros(n)
        self._modes: list[str] = ["learn"] * n
        # error footprints (eq. 7b): DOF -> bank of the wider activation; one spare gain matrix
        self._footprints: dict[int, KernelBank] = {}
        self._gm_spread = np.zeros((n, nk))
        self._update_masks()

    # ================================================================== configuration
    @property
    def modes(self) -> tuple[str, ...]:
        """The mode of every DOF: "learn", "adapt" or "repeat"."""
        return tuple(self._modes)

    def set_amplitude(self, r: float) -> None:
        """r of eq. (3) changed: the RLS's bounds, the selections (they hold r²) and eq. (6)'s
        goal term follow."""
        self._r = r
        self.rls.set_amplitude(r)
        self._inv_r0[...] = 1.0 / r
        self._update_masks()
        self.goal_changed()

    def goal_changed(self) -> None:
        """The goal term αz βz g changed: refresh its share of eq. (6)."""
        np.multiply(self._kg, 1.0 / self._r, out=self._ref[3])
        self._coef_omega = math.nan

    def set_mode(self, dof_or_dofs: int | Iterable[int], mode: Mode | str) -> None:
        """:meth:`PeriodicDMP.set_mode <wiping.dmp.primitive.PeriodicDMP.set_mode>`."""
        check_choice("mode", mode, MODES)
        if isinstance(dof_or_dofs, (int, np.integer)):
            dofs: Sequence[int] = [int(dof_or_dofs)]
        else:
            dofs = list(dof_or_dofs)
        for d in dofs:
            check_int("dof", d, 0, self._n - 1)
        for d in dofs:
            self._modes[int(d)] = mode
        self._update_masks()

    def set_modes(self, modes: Sequence[str]) -> None:
        """Every DOF's mode at once, ``modes[d]`` for DOF d (as a saved state holds them).

        Raises:
            ConfigError: not one mode per DOF, or an unknown mode (then nothing changes).
        """
        if len(modes) != self._n:
            raise ConfigError(f"modes must have {self._n} entries, got {len(modes)}")
        for mode in modes:
            check_choice("mode", mode, MODES)
        self._modes = list(modes)
        self._update_masks()

    def restart(self, dofs: Iterable[int], mode: Mode | str, p: float | None = None) -> None:
        """:meth:`PeriodicDMP.restart_learning
        <wiping.dmp.primitive.PeriodicDMP.restart_learning>`."""
        rows = list(dofs)
        for d in rows:
            check_int("dof", d, 0, self._n - 1)
        check_choice("mode", mode, MODES)
        params = self._params
        if p is None:
            p = params.p_init
        elif not params.p_min <= p <= params.p_ceiling:
            raise ConfigError(f"p must be in [{params.p_min:g}, {params.p_ceiling:g}], got {p:g}")
        self._P[rows] = p
        self.rls.reset_bounds()
        self.set_mode(rows, mode)

    def set_weights(self, weights: ArrayLike, P: ArrayLike | None = None) -> None:
        """:meth:`PeriodicDMP.set_weights <wiping.dmp.primitive.PeriodicDMP.set_weights>`."""
        shape = self._P.shape
        w = np.asarray(weights, dtype=float)
        if w.shape != shape:
            raise ConfigError(f"weights must have shape {shape}, got {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ConfigError("weights must be finite")
        if P is not None:
            p = np.asarray(P, dtype=float)
            lo, hi = self._params.p_min, self._params.p_ceiling
            if p.shape != shape:
                raise ConfigError(f"P must have shape {shape}, got {p.shape}")
            if not (np.all(p >= lo) and np.all(p <= hi)):
                raise ConfigError(f"P must be in [{lo:g}, {hi:g}]")
            self._P[:] = p
            self.rls.reset_bounds()
        self._w[:] = w

    def steady_covariance(self) -> float:
        """p̄ of :func:`wiping.dmp.rls.steady_covariance` for these kernels, λ, bounds and r."""
        p = self._params
        return rls.steady_covariance(p.width, p.forgetting, p.p_min, p.p_ceiling, self._r)

    def set_error_footprint(self, dofs: Iterable[int], spread_rad: float | None) -> None:
        """Spread the external error of ``dofs`` over the kernels with a wider activation.

        With a footprint of phase width σ (``spread_rad``) the update (7)–(8) of those DOFs uses,
        in place of Γi(φ),

            (7b)  Γ̃i(φ) = exp( h̃ (cos(φ − ci) − 1) ) · Σj Γj(φ) / Σj exp( h̃ (cos(φ − cj) − 1) ),
                  h̃ = 1 / σ²

        a von Mises window of standard deviation about σ around the current phase, scaled to the
        same total gain, so an error moves the weights of a wider, smooth neighbourhood of
        kernels instead of the one or two nearest. The forcing term (3) still uses the narrow
        Γi. Used by force coaching (``gains.force_coaching.spread_rad``); ``docs/method.md``.
        Arguments and errors: :meth:`PeriodicDMP.set_error_footprint
        <wiping.dmp.primitive.PeriodicDMP.set_error_footprint>`.
        """
        rows = [check_int("dof", d, 0, self._n - 1) for d in dofs]
        if spread_rad is None:
            for d in rows:
                self._footprints.pop(d, None)
            return
        sigma = check_range("spread_rad", spread_rad, 0.0, math.pi, lo_open=True)
        for d in rows:
            self._footprints[d] = KernelBank(self._params.n_kernels, 1.0 / (sigma * sigma))

    def _update_masks(self) -> None:
        modes = np.array(self._modes)
        learn = modes == "learn"
        self._learn_sel = self.rls.selection(learn)
        self._adapt_sel = self.rls.selection(modes == "adapt")
        self._update_sel = self.rls.selection(modes != "repeat")
        # the rows of KernelRLS.mixed's learning form (none with the global error, eq. (9g))
        adapt = (modes == "adapt").astype(float)
        rows = np.repeat((learn & (not self._global)).astype(float)[:, None], self._P.shape[1], 1)
        lam_rows = rows * self._update_sel.lam
        self._mixed_masks = (1.0 - adapt, adapt, rows, 1.0 - rows, lam_rows)

    # ================================================================== updates
    def learn(
        self, phase: float, omega: float, y_ref: ArrayLike, yd_ref: ArrayLike, ydd_ref: ArrayLike
    ) -> None:
        """Eqs. (6)–(9) at ``phase`` (Ω = ``omega``) for the DOFs in "learn"."""
        self._learning_target(omega, y_ref, yd_ref, ydd_ref)
        sel = self._learn_sel
        if not sel.any:
            return
        t = self._t
        bank = self._bank
        bank.evaluate(phase)
        gm = sel.tiled(bank.gamma_row, phase)
        if self._global:
            self._subtract_forcing(t)
            self.rls.adapt(gm, sel.lam, t)
        else:
            self.rls.learn(gm, sel.lam, t)

    def adapt(self, phase: float, e: ArrayLike) -> None:
        """Eqs. (7)–(8) (or (7b)) at ``phase`` with the error ``e`` for the DOFs in "adapt"."""
        ev = self._inputs.check("e", e)
        sel = self._adapt_sel
        if not sel.any:
            return
        bank = self._bank
        bank.evaluate(phase)
        t = self._t
        np.multiply(ev, self._inv_r0, out=t)
        gm = sel.tiled(bank.gamma_row, phase)
        if self._footprints:
            gm = self._spread(gm, sel, phase)
        self.rls.adapt(gm, sel.lam, t)

    def update(
        self,
        phase: float,
        omega: float,
        y_ref: ArrayLike,
        yd_ref: ArrayLike,
        ydd_ref: ArrayLike,
        e: ArrayLike,
    ) -> None:
        """:meth:`learn` and :meth:`adapt`, in one pass over the kernels when DOFs are in both
        modes (:meth:`~wiping.dmp.rls.KernelRLS.mixed`; the same numbers up to rounding)."""
        if self._learn_sel.any and self._adapt_sel.any:
            self._update_mixed(phase, omega, y_ref, yd_ref, ydd_ref, e)
            return
        if self._learn_sel.any:
            self.learn(phase, omega, y_ref, yd_ref, ydd_ref)
        if self._adapt_sel.any:
            self.adapt(phase, e)

    def _update_mixed(
        self,
        phase: float,
        omega: float,
        y_ref: ArrayLike,
        yd_ref: ArrayLike,
        ydd_ref: ArrayLike,
        e: ArrayLike,
    ) -> None:
        """:meth:`update` with DOFs in "learn" and in "adapt": one pass (eqs. (6)–(9) and
        (7)–(8))."""
        self._learning_target(omega, y_ref, yd_ref, ydd_ref)
        ev = self._inputs.check("e", e)
        t = self._t
        bank = self._bank
        bank.evaluate(phase)
        if self._global:
            self._subtract_forcing(t)
        # t ← f_targ / r on the learning DOFs, e / r on the adapted ones (float masks: a
        # boolean ``where=`` would allocate)
        learn_vec, adapt_vec, rows, others, learn_lam = self._mixed_masks
        np.multiply(t, learn_vec, out=t)
        np.multiply(ev, adapt_vec, out=self._tmp)
        np.multiply(self._tmp, self._inv_r0, out=self._tmp)
        np.add(t, self._tmp, out=t)
        sel = self._update_sel
        self.rls.mixed(sel.tiled(bank.gamma_row, phase), sel.lam, t, rows, others, learn_lam)

    # ================================================================== the RLS's inputs
    def _learning_target(
        self, omega: float, y_ref: ArrayLike, yd_ref: ArrayLike, ydd_ref: ArrayLike
    ) -> None:
        """Eq. (6) divided by r, per DOF, into ``self._t`` (checked finite)."""
        # the stack [ÿ_ref; y_ref; ẏ_ref; αz βz g / r] of eq. (6)
        shape = self._shape
        r0, r1, r2_ = self._ref_rows
        if type(ydd_ref) is np.ndarray and ydd_ref.shape == shape:
            np.copyto(r0, ydd_ref)
        else:
            r0[:] = check_vector("ydd_ref", ydd_ref, self._n)
        if type(y_ref) is np.ndarray and y_ref.shape == shape:
            np.copyto(r1, y_ref)
        else:
            r1[:] = check_vector("y_ref", y_ref, self._n)
        if type(yd_ref) is np.ndarray and yd_ref.shape == shape:
            np.copyto(r2_, yd_ref)
        else:
            r2_[:] = check_vector("yd_ref", yd_ref, self._n)
        if omega != self._coef_omega:
            self._set_coef(omega)
        t = self._t
        # (6) divided by r: (ÿ/Ω² + αβ y + α ẏ/Ω − αβ g) / r
        self._coef.dot(self._ref, out=t)
        t.dot(t, out=self._s0)
        if not math.isfinite(self._s0):
            self._check_references()

    def _subtract_forcing(self, t: FloatArray) -> None:
        """t ← t − f(φ) / r (eq. (9g)), with the kernels evaluated at the current phase."""
        fa = self._fa
        self._wa.dot(self._bank.gamma, out=fa)
        self._sc0.fill(1.0 / fa.item(self._n))
        np.multiply(self._fa_head, self._sc0, out=self._tmp)
        np.subtract(t, self._tmp, out=t)

    def _set_coef(self, omega: float) -> None:
        inv_r = 1.0 / self._r
        c = self._coef
        c[0] = inv_r / (omega * omega)
        c[1] = self._k * inv_r
        c[2] = self._alpha * inv_r / omega
        c[3] = -1.0
        self._coef_omega = omega

    def _check_references(self) -> None:
        for row, name in ((1, "y_ref"), (2, "yd_ref"), (0, "ydd_ref")):
            v = self._ref[row]
            if not np.all(np.isfinite(v)):
                raise ConfigError(f"{name} must be finite, got {v.tolist()}")
        raise ConfigError("the forcing target of eq. (6) overflows (references too large)")

    def _spread(self, gm: FloatArray, sel: rls.RowSelection, phase: float) -> FloatArray:
        """The gains Γ r² of eq. (7) with the rows of DOFs that have an error footprint
        replaced by the footprint's activations, scaled to the same sum (eq. 7b)."""
        out = self._gm_spread
        out[...] = gm
        total = float(self._bank.gamma.sum())
        for dof, fb in self._footprints.items():
            g = fb.evaluate(phase)
            np.multiply(g, sel.mask_r2.item(dof) * total / float(g.sum()), out=out[dof])
        return out
