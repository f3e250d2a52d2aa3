"""The periodic dynamic movement primitive: n DOFs, one phase, online learning, eqs. (1)–(9).

For every DOF j (all DOFs share φ and Ω; g, y, z, f are per DOF)::

    (1)  dz/dt   = Ω ( αz ( βz (g − y) − z ) + f(φ) + d )     d: optional coupling, eq. (15)
    (2)  dy/dt   = Ω z                                           ẏ = Ω z
    (3)  f(φ)    = r Σi Γi(φ) wi / Σi Γi(φ)
    (4)  Γi(φ)   = exp( hi (cos(φ − ci) − 1) )
    (5)  dφ/dt   = Ω                                             (or an adaptive oscillator)

Learning, per DOF and kernel, recursive least squares with forgetting λ (:mod:`wiping.dmp.rls`)::

    (6)  f_targ = ÿ_ref/Ω² − αz ( βz (g − y_ref) − ẏ_ref/Ω )
    (8)  Pi ← ( Pi − Γi Pi² r² / (λ + Γi Pi r²) ) / λ,   then clipped to [p_min, p_max]
    (7)  wi ← wi + Γi Pi r e
    (9)  e  = f_targ − wi r

Every DOF is in one of three modes (:meth:`PeriodicDMP.set_mode`): ``"learn"`` (updated by
:meth:`~PeriodicDMP.learn_from_reference`, eqs. (6)–(9)), ``"adapt"`` (updated by
:meth:`~PeriodicDMP.update_from_error` with an external error, eqs. (7)–(8) with e from
eqs. (14), (16) or (17)) or ``"repeat"`` (frozen). A new DMP starts with every DOF in
``"learn"``.

Typical loop at time t_k (reference sampled at t_k)::

    dmp.learn_from_reference(y_ref, yd_ref, ydd_ref)   # at φ_k
    y = dmp.step(dt)                                   # y_{k+1}, φ_{k+1}

The hot path (one :meth:`~PeriodicDMP.step` plus one update) allocates no arrays: all work
is done in preallocated buffers with ``out=``, vectorised over DOFs and kernels.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wiping.dmp import batch, rls
from wiping.dmp.batch import BatchFit, FitMethod
from wiping.dmp.integrators import step_matrix
from wiping.dmp.kernels import KernelBank
from wiping.dmp.params import DMPParams, euler_step_limit
from wiping.dmp.phase import (
    AdaptiveFrequencyOscillator,
    ConstantPhase,
    PhaseSource,
    phase_source_from_state,
)
from wiping.dmp.state import MODES, DMPState, read_state, write_state
from wiping.errors import ConfigError, StateFileError
from wiping.util.validation import (
    check_choice,
    check_int,
    check_positive,
    check_range,
    check_vector,
)

FloatArray = NDArray[np.float64]
_F64 = np.dtype(np.float64)
_INF = math.inf
Mode = Literal["learn", "adapt", "repeat"]


def _readonly(a: FloatArray) -> FloatArray:
    v = a.view()
    v.flags.writeable = False
    return v


class PeriodicDMP:
    """An n-DOF periodic DMP with online RLS learning, eqs. (1)–(9) (see module docstring).

    Args:
        params: the configuration (:class:`DMPParams`).
        goal: g, one value per DOF (the centre the oscillation is anchored to); its length
            is the number of DOFs.
        omega: Ω > 0 in rad/s. With a ``phase_source`` it is that source's (initial) Ω;
            ``None`` keeps the source's own Ω.
        y0: initial y (default: the goal); z starts at 0.
        phase: initial φ (rad; wrapped to [0, 2π), the period counter starts at 0).
        phase_source: default: the one ``params.phase_source`` names, a
            :class:`ConstantPhase` or an
            :class:`~wiping.dmp.phase.AdaptiveFrequencyOscillator` with ``params.afo`` (to learn
            a demonstration of unknown period: pass its input as ``step(dt, signal=u)``).
    """

    def __init__(
        self,
        params: DMPParams,
        goal: ArrayLike,
        omega: float | None,
        y0: ArrayLike | None = None,
        phase: float = 0.0,
        phase_source: PhaseSource | None = None,
    ) -> None:
        if not isinstance(params, DMPParams):
            raise ConfigError(f"params must be a DMPParams, got {type(params).__name__}")
        self.params = params
        goal_arr = np.asarray(goal, dtype=float).reshape(-1) if np.ndim(goal) <= 1 else None
        if goal_arr is None or goal_arr.size < 1:
            raise ConfigError(f"goal must be a vector of at least one number, got {goal!r}")
        n, nk = goal_arr.size, params.n_kernels
        self._n = n
        if phase_source is None:
            if omega is None:
                raise ConfigError("omega must be > 0, got None")
            if params.phase_source == "afo":
                phase_source = AdaptiveFrequencyOscillator(omega, params.afo, phase)
            else:
                phase_source = ConstantPhase(omega, phase)
        elif not isinstance(phase_source, PhaseSource):
            raise ConfigError(
                f"phase_source must be a PhaseSource, got {type(phase_source).__name__}"
            )
        else:
            phase_source.reset(phase, omega)
        self._phase_source = phase_source

        # --- constants of the configuration
        self._alpha = params.alpha_z
        self._beta = params.beta
        self._k = params.stiffness
        self._lam = params.forgetting
        self._p_min = params.p_min
        self._p_max = params.p_ceiling
        self._integrator = params.integrator
        self._global = params.learning_error == "global"
        self._tau_max = euler_step_limit(params) if params.integrator == "euler" else math.inf

        # --- state
        # rows y, z, u' of the step (see step()); column n is a spare that carries Σ Γ
        self._xa = np.zeros((3, n + 1))
        self._y = self._xa[0, :n]
        self._z = self._xa[1, :n]
        self._xs = self._xa[:2]
        self._u = self._xa[2]
        self._wa = np.ones((n + 1, nk))  # rows 0..n-1: weights w; row n: ones (gives Σ Γ)
        self._w = self._wa[:n]
        self._w[:] = 0.0
        self._P = np.full((n, nk), params.p_init)
        self._goal = np.zeros(n)
        self._r = params.r
        self._modes: list[str] = ["learn"] * n

        # --- buffers
        self._bank = KernelBank(nk, params.width)
        self._S = np.zeros((2, 3))  # S(τ) of the integrator
        self._Ss = np.zeros((2, 3))  # S with its input column scaled by r / Σ Γ
        self._tau = math.nan
        self._xn = np.zeros((2, n + 1))
        self._c = np.zeros((2, n + 1))  # S[:, 2] ⊗ αz βz g (the goal's share of the input)
        self._cd = np.zeros((2, n + 1))  # the same plus the coupling term d
        self._drow = np.zeros((1, n + 1))  # d, with a zero in the spare column
        self._drow_head = self._drow[0, :n]
        self._scol = np.zeros((2, 1))  # S[:, 2] as a contiguous column
        self._fa = np.zeros(n + 1)  # Σ Γ w per DOF, then Σ Γ
        self._fa_head = self._fa[:n]
        self._inv_r0 = np.array(1.0 / self._r)  # 0-d
        self._s0 = np.zeros(())  # 0-d scratch for dot products
        self._sc0 = np.zeros(())  # 0-d scratch for a scale factor
        self._kg = np.zeros(n)  # αz βz g
        # eq. (6) / r as one product: coef @ [ÿ_ref; y_ref; ẏ_ref; αz βz g / r]
        self._ref = np.zeros((4, n))
        self._ref_rows = (self._ref[0], self._ref[1], self._ref[2])
        self._coef = np.zeros(4)
        self._coef_omega = math.nan
        self._t = np.zeros(n)  # f_targ / r (or e / r) per DOF
        self._tmp = np.zeros(n)
        self._yd = np.zeros(n)
        self._rls = rls.KernelRLS(self._w, self._P, self._lam, self._p_min, self._p_max, self._r)
        self._shape = (n,)
        # error footprints (eq. 7b): DOF -> bank of the wider activation; one spare gain matrix
        self._footprints: dict[int, KernelBank] = {}
        self._gm_spread = np.zeros((n, nk))

        self._y_ro = _readonly(self._y)
        self._z_ro = _readonly(self._z)
        self._yd_ro = _readonly(self._yd)
        self._w_ro = _readonly(self._w)
        self._P_ro = _readonly(self._P)

        self.goal = goal
        self._y[:] = self._goal if y0 is None else check_vector("y0", y0, n)
        self._update_masks()

    # ================================================================== properties
    @property
    def n_dofs(self) -> int:
        """Number of DOFs."""
        return self._n

    @property
    def y(self) -> FloatArray:
        """Position y per DOF (read-only view of the live state: copy it to keep it)."""
        return self._y_ro

    @property
    def z(self) -> FloatArray:
        """Scaled velocity z = ẏ/Ω per DOF (read-only view of the live state)."""
        return self._z_ro

    @property
    def yd(self) -> FloatArray:
        """Velocity ẏ = Ω z per DOF (read-only view of a buffer refreshed on each access)."""
        np.multiply(self._z, self._phase_source.omega, out=self._yd)
        return self._yd_ro

    @property
    def phase(self) -> float:
        """φ, wrapped to [0, 2π)."""
        return self._phase_source.phase

    @property
    def period_index(self) -> int:
        """Number of completed periods (wraps of φ past 2π)."""
        return self._phase_source.period_index

    @property
    def phase_unwrapped(self) -> float:
        """2π · period_index + φ."""
        return self._phase_source.phase_unwrapped

    @property
    def omega(self) -> float:
        """Ω (rad/s), owned by the phase source."""
        return self._phase_source.omega

    @omega.setter
    def omega(self, value: float) -> None:
        self._phase_source.omega = value

    @property
    def phase_source(self) -> PhaseSource:
        """The phase source (shared φ and Ω)."""
        return self._phase_source

    @property
    def weights(self) -> FloatArray:
        """w, shape (n_dofs, N) (read-only view of the live weights)."""
        return self._w_ro

    @property
    def P(self) -> FloatArray:  # noqa: N802 (the paper's name)
        """RLS covariance per DOF and kernel, shape (n_dofs, N) (read-only live view)."""
        return self._P_ro

    @property
    def goal(self) -> FloatArray:
        """g per DOF (a copy); assignable."""
        return self._goal.copy()

    @goal.setter
    def goal(self, value: ArrayLike) -> None:
        self._goal[:] = check_vector("goal", value, self._n)
        self._refresh_goal_terms()

    @property
    def amplitude(self) -> float:
        """r of eq. (3) (> 0); assignable (scales the whole forcing term)."""
        return self._r

    @amplitude.setter
    def amplitude(self, value: float) -> None:
        self._r = check_positive("amplitude", value)
        self._rls.set_amplitude(self._r)
        self._inv_r0[...] = 1.0 / self._r
        self._update_masks()
        self._refresh_goal_terms()

    @property
    def modes(self) -> tuple[str, ...]:
        """The mode of every DOF: "learn", "adapt" or "repeat"."""
        return tuple(self._modes)

    def _refresh_goal_terms(self) -> None:
        np.multiply(self._goal, self._k, out=self._kg)
        np.multiply(self._kg, 1.0 / self._r, out=self._ref[3])
        self._tau = math.nan  # the goal term of the step is refreshed with S
        self._coef_omega = math.nan

    # ================================================================== evaluation
    def activations(self) -> FloatArray:
        """Γ(φ), eq. (4), at the current phase (a new array, shape (N,))."""
        return self._bank.evaluate(self._phase_source.phase).copy()

    def forcing(self) -> FloatArray:
        """f(φ), eq. (3), per DOF at the current phase (a new array)."""
        g = self._bank.evaluate(self._phase_source.phase)
        return np.asarray(self._r * (self._w @ g) / g.sum())

    # ================================================================== integration
    def step(
        self, dt: float, coupling: ArrayLike | None = None, signal: float | None = None
    ) -> FloatArray:
        """Integrate eqs. (1), (2) and (5) over ``dt`` seconds.

        f is evaluated at the current φ and held over the step; the transformation system
        is advanced with the configured integrator, then the phase source (with the input
        sample ``signal`` if it is an adaptive oscillator).

        Args:
            dt: time step (s), > 0.
            coupling: optional d per DOF, added inside Ω(...) of eq. (1) (eq. (15)).
            signal: input u(t) for an adaptive phase source (ignored by ConstantPhase).

        Returns:
            y after the step: a read-only view of the live state (valid until the next
            step; copy it to keep it).
        """
        if not 0.0 < dt < _INF:
            check_positive("dt", dt)
        src = self._phase_source
        tau = src.omega * dt
        if tau != self._tau:
            self._set_tau(tau)
        # (3)–(4): u' = [Σ Γ w per DOF, Σ Γ] in one product; f = r u'/Σ Γ. The step is
        # [y, z] ← S [y, z, f + αz βz g + d] = Ss [y, z, u'] + S[:, 2] ⊗ (αz βz g + d), with
        # Ss = S whose input column is scaled by r / Σ Γ (two scalar writes).
        u = self._u
        self._wa.dot(self._bank.evaluate(src.phase), out=u)
        scale = self._r / u.item(self._n)
        ss, sm = self._Ss, self._S
        ss[0, 2] = sm.item(0, 2) * scale
        ss[1, 2] = sm.item(1, 2) * scale
        ss.dot(self._xa, out=self._xn)
        if coupling is None:
            c = self._c
        else:
            c = self._cd
            self._drow_head[...] = self._vector("coupling", coupling)
            self._scol.dot(self._drow, out=c)  # S[:, 2] ⊗ d
            np.add(c, self._c, out=c)
        np.add(self._xn, c, out=self._xs)  # (1)–(2)
        src.step(dt, signal)  # (5)
        return self._y_ro

    def _set_tau(self, tau: float) -> None:
        if tau >= self._tau_max:
            raise ConfigError(
                f"omega*dt must be < {self._tau_max:g} for the euler integrator, got {tau:g}"
            )
        sm = step_matrix(self._integrator, tau, self._alpha, self._k, out=self._S)
        self._Ss[:, :2] = sm[:, :2]
        self._scol[:] = sm[:, 2:]
        np.multiply(self._scol, self._kg, out=self._c[:, : self._n])
        self._tau = tau

    def _vector(self, name: str, value: ArrayLike) -> FloatArray:
        """``value`` as a finite vector of n_dofs (no copy for an ndarray of that shape)."""
        if type(value) is np.ndarray and value.shape == self._shape and value.dtype is _F64:
            value.dot(value, out=self._s0)  # finite unless NaN/inf (or overflow)
            if math.isfinite(self._s0):
                return value
        return check_vector(name, value, self._n)

    # ================================================================== learning
    def learn_from_reference(self, y_ref: ArrayLike, yd_ref: ArrayLike, ydd_ref: ArrayLike) -> None:
        """One RLS update, eqs. (6)–(9), at the current phase, of the DOFs in mode "learn".

        Entries of DOFs not in "learn" are ignored but must be finite.

        Args:
            y_ref: reference position per DOF.
            yd_ref: reference velocity per DOF.
            ydd_ref: reference acceleration per DOF.

        Raises:
            ConfigError: a reference of the wrong length or not finite, or a forcing target
                that overflows.
        """
        self._learning_target(y_ref, yd_ref, ydd_ref)
        sel = self._learn_sel
        if not sel.any:
            return
        t = self._t
        phase = self._phase_source.phase
        bank = self._bank
        bank.evaluate(phase)
        gm = sel.tiled(bank.gamma_row, phase)
        if self._global:
            self._subtract_forcing(t)
            self._rls.adapt(gm, sel.lam, t)
        else:
            self._rls.learn(gm, sel.lam, t)

    def _learning_target(self, y_ref: ArrayLike, yd_ref: ArrayLike, ydd_ref: ArrayLike) -> None:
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
        omega = self._phase_source.omega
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

    def update_from_error(self, e: ArrayLike) -> None:
        """One RLS update, eqs. (7)–(8), with an external error e per DOF (same for all kernels).

        The hook for the Direct (14), Diff (16) and coaching (17) laws: for every DOF in
        mode "adapt", wi ← wi + Γi Pi r e with Pi updated by (8). Other DOFs are untouched.

        Args:
            e: error per DOF (forcing units).

        Raises:
            ConfigError: ``e`` of the wrong length or not finite (NaN/inf).
        """
        ev = self._vector("e", e)
        sel = self._adapt_sel
        if not sel.any:
            return
        phase = self._phase_source.phase
        bank = self._bank
        bank.evaluate(phase)
        t = self._t
        np.multiply(ev, self._inv_r0, out=t)
        gm = sel.tiled(bank.gamma_row, phase)
        if self._footprints:
            gm = self._spread(gm, sel, phase)
        self._rls.adapt(gm, sel.lam, t)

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

        Args:
            dofs: the DOFs.
            spread_rad: σ in rad, in (0, π]; ``None`` removes the footprint (plain eq. (7)).

        Raises:
            ConfigError: a DOF out of range or σ outside (0, π].
        """
        rows = [check_int("dof", d, 0, self._n - 1) for d in dofs]
        if spread_rad is None:
            for d in rows:
                self._footprints.pop(d, None)
            return
        sigma = check_range("spread_rad", spread_rad, 0.0, math.pi, lo_open=True)
        for d in rows:
            self._footprints[d] = KernelBank(self.params.n_kernels, 1.0 / (sigma * sigma))

    def update(self, y_ref: ArrayLike, yd_ref: ArrayLike, ydd_ref: ArrayLike, e: ArrayLike) -> None:
        """One RLS update of every DOF by its mode, at the current phase.

        DOFs in "learn" learn the reference through eqs. (6)–(9)
        (:meth:`learn_from_reference`), DOFs in "adapt" take the external error ``e`` through
        eqs. (7)–(8) (:meth:`update_from_error`), DOFs in "repeat" are left alone. Every
        argument has one entry per DOF; the entries a DOF's mode does not use are ignored but
        must be finite. With DOFs in both modes the two updates are done in one pass over the
        kernels (:meth:`~wiping.dmp.rls.KernelRLS.mixed`; the same numbers up to rounding).
        """
        if self._learn_sel.any and self._adapt_sel.any:
            self._update_mixed(y_ref, yd_ref, ydd_ref, e)
            return
        if self._learn_sel.any:
            self.learn_from_reference(y_ref, yd_ref, ydd_ref)
        if self._adapt_sel.any:
            self.update_from_error(e)

    def _update_mixed(
        self, y_ref: ArrayLike, yd_ref: ArrayLike, ydd_ref: ArrayLike, e: ArrayLike
    ) -> None:
        """:meth:`update` with DOFs in "learn" and in "adapt": one pass (eqs. (6)–(9) and
        (7)–(8))."""
        self._learning_target(y_ref, yd_ref, ydd_ref)
        ev = self._vector("e", e)
        t = self._t
        phase = self._phase_source.phase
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
        self._rls.mixed(sel.tiled(bank.gamma_row, phase), sel.lam, t, rows, others, learn_lam)

    # ================================================================== modes
    def restart_learning(
        self, dofs: Iterable[int], mode: Mode | str, p: float | None = None
    ) -> None:
        """Put ``dofs`` in ``mode`` with every kernel's covariance set to ``p`` (weights kept).

        Args:
            dofs: the DOFs.
            mode: "learn", "adapt" or "repeat".
            p: the covariance Pi every kernel of ``dofs`` restarts from, in [p_min, p_max].
                ``None`` (the RLS's own restart) gives a fresh ``params.p_init``: the weights
                are then as open to new data as before any sample. A force law passes
                :meth:`steady_covariance` instead (``AdaptationLaw.start``), so that its gain
                per period holds from the first tick (``docs/method.md``, section 10).

        Raises:
            ConfigError: a DOF out of range, an unknown mode or ``p`` out of its bounds (then
                nothing changes).
        """
        rows = list(dofs)
        for d in rows:
            check_int("dof", d, 0, self._n - 1)
        check_choice("mode", mode, MODES)
        if p is None:
            p = self.params.p_init
        elif not self._p_min <= p <= self._p_max:
            raise ConfigError(f"p must be in [{self._p_min:g}, {self._p_max:g}], got {p:g}")
        self._P[rows] = p
        self._rls.reset_bounds()
        self.set_mode(rows, mode)

    def steady_covariance(self) -> float:
        """p̄ = min(max(p_min, (1 − λ)/(r² Γ̄)), p_max), the P an excited kernel of this DMP sits at
        (:func:`wiping.dmp.rls.steady_covariance`, with the current amplitude r)."""
        return rls.steady_covariance(
            self.params.width, self._lam, self._p_min, self._p_max, self._r
        )

    def set_mode(self, dof_or_dofs: int | Iterable[int], mode: Mode | str) -> None:
        """Put one DOF or several in ``mode``.

        Args:
            dof_or_dofs: a DOF index or several.
            mode: "learn", "adapt" or "repeat" (frozen).

        Raises:
            ConfigError: an unknown mode or a DOF out of range (then nothing changes).
        """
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

    def _update_masks(self) -> None:
        modes = np.array(self._modes)
        learn = modes == "learn"
        self._learn_sel = self._rls.selection(learn)
        self._adapt_sel = self._rls.selection(modes == "adapt")
        self._update_sel = self._rls.selection(modes != "repeat")
        # the rows of KernelRLS.mixed's learning form (none with the global error, eq. (9g))
        adapt = (modes == "adapt").astype(float)
        rows = np.repeat((learn & (not self._global)).astype(float)[:, None], self._w.shape[1], 1)
        lam_rows = rows * self._update_sel.lam
        self._mixed_masks = (1.0 - adapt, adapt, rows, 1.0 - rows, lam_rows)

    # ================================================================== direct access
    def set_weights(self, weights: ArrayLike, P: ArrayLike | None = None) -> None:
        """Overwrite w (and optionally P).

        Args:
            weights: w, shape (n_dofs, N), finite.
            P: the covariances, shape (n_dofs, N), within [p_min, p_max]; ``None`` keeps P.

        Raises:
            ConfigError: a wrong shape, non-finite weights or P out of its bounds.
        """
        shape = self._w.shape
        w = np.asarray(weights, dtype=float)
        if w.shape != shape:
            raise ConfigError(f"weights must have shape {shape}, got {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ConfigError("weights must be finite")
        if P is not None:
            p = np.asarray(P, dtype=float)
            if p.shape != shape:
                raise ConfigError(f"P must have shape {shape}, got {p.shape}")
            if not (np.all(p >= self._p_min) and np.all(p <= self._p_max)):
                raise ConfigError(f"P must be in [{self._p_min:g}, {self._p_max:g}]")
            self._P[:] = p
            self._rls.reset_bounds()
        self._w[:] = w

    def reset_state(self, y: ArrayLike | None = None, z: ArrayLike | None = None) -> None:
        """Set y and z; weights and phase are kept.

        Args:
            y: the position per DOF (default: the goal).
            z: the scaled velocity per DOF (default: 0).
        """
        self._y[:] = self._goal if y is None else check_vector("y", y, self._n)
        self._z[:] = 0.0 if z is None else check_vector("z", z, self._n)

    # ================================================================== batch fit
    def fit_batch(
        self,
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
        """Fit all DOFs to a demonstration sampled in time over whole periods.

        The weights follow from eq. (6) at every sample by locally weighted regression or global
        least squares, P from what RLS with λ = 1 would hold after the demonstration, so online
        learning or adaptation can continue from the fit (:func:`wiping.dmp.batch.fit_demonstration`
        has the method).

        Args:
            t: sample times (s), shape (K,), K >= 5, uniform, covering ``n_periods`` periods
                without repeating the first sample at the end, within ±1e12 s, spaced by at
                least 1e-9 s.
            y_demo: positions, shape (K, n_dofs) (or (K,) for one DOF), within ±1e100.
            n_periods: number of whole periods in the record, at most K/2 (at least two
                samples per period).
            method: "lwr" or "ls".
            derivative: "fft" (spectral) or "central" (4th-order periodic differences).
            set_goal: set g to the mean of the demonstration first.
            reset_state: put y, z on the demonstration's first sample (at the current φ).
            update_omega: set the phase source's Ω to the demonstration's.

        Returns:
            :class:`~wiping.dmp.batch.BatchFit` (Ω, period, dt, residual of the forcing fit).

        Raises:
            ConfigError: one line naming the argument, for inputs out of these ranges, not
                real numbers, not uniformly spaced, a kernel that no sample reaches, or a fit
                that would not be finite (e.g. overflow with a tiny amplitude r). The DMP is
                changed only when the fit succeeds.
        """
        return batch.fit_demonstration(
            self,
            t,
            y_demo,
            n_periods=n_periods,
            method=method,
            derivative=derivative,
            set_goal=set_goal,
            reset_state=reset_state,
            update_omega=update_omega,
        )

    # ================================================================== state and files
    def state(self) -> DMPState:
        """A snapshot of everything needed to continue exactly.

        Returns:
            The :class:`DMPState` (arrays are copies).
        """
        return DMPState(
            params=self.params,
            goal=self._goal.copy(),
            amplitude=self._r,
            y=self._y.copy(),
            z=self._z.copy(),
            weights=self._w.copy(),
            P=self._P.copy(),
            modes=tuple(self._modes),
            phase_source=self._phase_source.get_state(),
        )

    @classmethod
    def from_state(cls, state: DMPState, where: str = "DMP state") -> PeriodicDMP:
        """A DMP that continues exactly from ``state``.

        Args:
            state: a snapshot (:meth:`state` or :func:`~wiping.dmp.state.read_state`).
            where: the prefix of error messages.

        Returns:
            The DMP.

        Raises:
            StateFileError: if the state does not pass :meth:`DMPState.check`.
        """
        state.check(where)
        try:
            src = phase_source_from_state(state.phase_source)
        except ConfigError as exc:
            raise StateFileError(f"{where}: invalid phase source: {exc}") from None
        dmp = cls(state.params, state.goal, None, y0=state.y, phase_source=src)
        # reset() inside __init__ restarted the period counter: restore the source exactly
        dmp._phase_source = phase_source_from_state(state.phase_source)
        dmp._r = float(state.amplitude)
        dmp._rls.set_amplitude(dmp._r)
        dmp._inv_r0[...] = 1.0 / dmp._r
        dmp._refresh_goal_terms()
        dmp._z[:] = state.z
        dmp._w[:] = state.weights
        dmp._P[:] = state.P
        dmp._rls.reset_bounds()
        dmp._modes = list(state.modes)
        dmp._update_masks()
        return dmp

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`state` to ``path`` (:func:`~wiping.dmp.state.write_state`).

        Args:
            path: ``*.json`` for JSON, any other name for ``.npz``.

        Raises:
            StateFileError: if the state would not be readable (e.g. NaN weights); the
                file is then not touched.
        """
        write_state(self.state(), path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> PeriodicDMP:
        """Read a file written by :meth:`save`.

        Args:
            path: the file.

        Returns:
            A DMP that continues exactly where the saved one stopped.

        Raises:
            StateFileError: on any problem with the file (one line naming it).
        """
        return cls.from_state(read_state(path), f"DMP state file {path}")

    def __repr__(self) -> str:
        p = self.params
        return (
            f"PeriodicDMP(n_dofs={self._n}, n_kernels={p.n_kernels}, omega={self.omega:g}, "
            f"phase={self.phase:.4f}, period_index={self.period_index}, modes={self.modes})"
        )
