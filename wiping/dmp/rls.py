"""Incremental locally weighted regression: recursive least squares per kernel, eqs. (6)–(9).

For every DOF and every kernel i (Γi = Γi(φ) at the current phase, r the amplitude)::

    (6)  f_targ = ÿ_ref/Ω² − αz ( βz (g − y_ref) − ẏ_ref/Ω )
    (8)  Pi ← ( Pi − Γi Pi² r² / (λ + Γi Pi r²) ) / λ
    (7)  wi ← wi + Γi Pi r e            (with the updated Pi)
    (9)  e  = f_targ − wi r             (a different e for every kernel)

Written with q = Γi r² Pi and D = λ + q, (8) is Pi ← Pi / D (the same number, without the
cancellation of the printed form) and (7) with (9) is wi ← (λ wi + q f_targ / r) / D. After
each update P is clipped to [p_min, p_max] (floor: learning never stalls; ceiling: no wind-up
of kernels that are not excited while λ < 1).

The same recursion with an externally supplied error e per DOF, the same for every kernel
(the Direct and Diff force errors and coaching, eqs. (14), (16), (17)), is
``wi ← wi + (q / D) e / r`` (:meth:`KernelRLS.adapt`).

The recursion is batch weighted least squares computed one sample at a time: its closed form
after K samples is :func:`wiping.dmp.batch.batch_rls`, and with λ = 1 and no prior it is plain
locally weighted regression (:func:`wiping.dmp.batch.batch_lwr`).

A note on accuracy: each kernel fits a constant to f over a von Mises window of variance
≈ 1/h, and (3) averages the weights again, so harmonic m of f is reproduced scaled by about
(1 − m²/(2h))² ≈ 1 − m²/h; with N = 25, h = 2.5 N this is 1.6 % on the fundamental.
``learning_error="global"`` (e = f_targ − f(φ), the same for every kernel) and
:func:`wiping.dmp.batch.batch_ls` (global least squares) do not have this bias.

The gain per period of the recursion (how much of an external error a weight takes up in one
period, and the P an excited kernel sits at: :func:`pass_gain`, :func:`steady_covariance`) is
at the end of this module.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from wiping.errors import ConfigError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class RowSelection:
    """The DOFs one kind of update touches, in the form the allocation-free updates need.

    Instead of masked (``where=``) or broadcasting ufuncs, which allocate iterator buffers,
    the updates use same-shape arrays: Γ r² tiled into the selected rows only (``gm``: zero
    rows elsewhere, so q = 0 there) and a matrix ``lam`` holding λ in selected rows and 1
    elsewhere (so D = 1 and P, w stay exactly unchanged).

    Args:
        selected: (n_dofs,) booleans, True for the DOFs to update.
        n_kernels: N.
        lam: the forgetting factor λ.
        r2: r², the squared amplitude.
    """

    def __init__(self, selected: NDArray[np.bool_], n_kernels: int, lam: float, r2: float) -> None:
        sel = np.asarray(selected, dtype=bool).reshape(-1)
        n = sel.size
        self.selected = sel.copy()
        self.any = bool(sel.any())
        self.all = bool(sel.all())
        self.mask_r2 = np.where(sel, r2, 0.0).reshape(n, 1)
        self.lam = np.repeat(np.where(sel, lam, 1.0).reshape(n, 1), n_kernels, axis=1)
        self.gm = np.zeros((n, n_kernels))
        self._phase = math.nan

    def tiled(self, gamma_row: FloatArray, phase: float) -> FloatArray:
        """Γ(φ) r² in the selected rows, 0 elsewhere (cached per phase).

        Args:
            gamma_row: Γ(φ), shape (1, N).
            phase: φ, the cache key.

        Returns:
            The (n_dofs, N) buffer :attr:`gm` (owned by the selection).
        """
        if phase != self._phase:
            self.mask_r2.dot(gamma_row, out=self.gm)
            self._phase = phase
        return self.gm


class KernelRLS:
    """Per-kernel RLS of all DOFs, updated in place in preallocated buffers.

    Holds (views of) the weights ``w`` and covariances ``p`` (both (n_dofs, N)) of a DMP, the
    forgetting factor λ and the bounds on P. :meth:`learn` is eqs. (7)–(9), :meth:`adapt`
    eqs. (7)–(8) with an external error; both update the rows of a :class:`RowSelection`.
    Per-DOF numbers enter through a diagonal matrix (``diag(f) @ q``) so that no ufunc
    broadcasts: the updates allocate nothing.

    The floor and ceiling are applied lazily but exactly: P / (λ + q) lies in
    [P / (λ + r² P), P / λ] (0 <= Γ <= 1; floating-point rounding is monotonic), so the
    scalar bounds ``lo <= min P`` and ``hi >= max P`` follow ``lo ← min(lo, lo / (λ + r² lo))``
    and ``hi ← hi / λ``; P is inspected (and, if needed, clipped, with the form of (7) that
    uses the clipped P) only when a bound crosses p_min or p_max, and only on that side. Whether
    P is clipped
    depends on P alone, so results do not depend on the bounds' history (a reloaded DMP
    continues bit for bit). The lower recursion never crosses its fixed point (1 − λ)/r², so
    when that is above p_min (e.g. 5e-4 at λ = 0.9995, r = 1, above p_min = 1e-4) the floor
    can never bite and is not tracked. With the package default p_min = 0.05 it bites on
    every update once the kernels have converged, so min P is read every update (max P only
    when ``hi`` passes p_max): that inspection allocates nothing either (:meth:`_min`). Call
    :meth:`reset_bounds`
    whenever P is written from outside.

    Args:
        w: the weights, (n_dofs, N), updated in place.
        p: the covariances P, (n_dofs, N), C-contiguous, updated in place.
        forgetting: λ in (0, 1].
        p_min: the floor on P.
        p_max: the ceiling on P.
        r: the amplitude r of eq. (3).

    Raises:
        ValueError: if ``p`` is not C-contiguous.
    """

    def __init__(
        self,
        w: FloatArray,
        p: FloatArray,
        forgetting: float,
        p_min: float,
        p_max: float,
        r: float = 1.0,
    ) -> None:
        self.w = w
        self.p = p
        self.lam = float(forgetting)
        self.p_min = float(p_min)
        self.p_max = float(p_max)
        n, nk = w.shape
        self.n_kernels = nk
        self._q = np.zeros((n, nk))
        self._d = np.zeros((n, nk))
        self._t = np.zeros((n, nk))
        self._u = np.zeros((n, nk))
        self._diag = np.zeros((n, n))  # diag(f/r) or diag(e/r)
        self._diag_view = np.lib.stride_tricks.as_strided(
            self._diag, shape=(n,), strides=((n + 1) * self._diag.itemsize,)
        )
        # full-shape bounds: a 0-d operand would make the ufunc broadcast (and allocate)
        self._p_min_full = np.full((n, nk), self.p_min)
        self._p_max_full = np.full((n, nk), self.p_max)
        # min and max of P without numpy's reductions (p.min() allocates ≈ 1 KB per call):
        # argmin/argmax of a flat view into preallocated 0-d indices allocate nothing
        if not p.flags.c_contiguous:
            raise ValueError("KernelRLS needs a C-contiguous P (it reads it through a flat view)")
        self._p_flat = p.reshape(-1)
        self._i_min = np.zeros((), dtype=np.intp)
        self._i_max = np.zeros((), dtype=np.intp)
        self.lo = 0.0
        self.hi = math.inf
        self.r2 = 1.0
        self._track_floor = True
        self.set_amplitude(r)

    def set_amplitude(self, r: float) -> None:
        """Set r of eq. (3) (Γ r² <= r² enters the P bounds) and reset the bounds.

        Selections made before must be rebuilt (:meth:`selection`): they hold Γ r².

        Args:
            r: the amplitude, > 0.
        """
        self.r2 = float(r) * float(r)
        self._track_floor = (1.0 - self.lam) < self.p_min * self.r2
        self.reset_bounds()

    def selection(self, selected: NDArray[np.bool_]) -> RowSelection:
        """A :class:`RowSelection` of these DOFs for the current λ and r.

        Args:
            selected: (n_dofs,) booleans, True for the DOFs to update.

        Returns:
            The selection.
        """
        return RowSelection(selected, self.n_kernels, self.lam, self.r2)

    def reset_bounds(self) -> None:
        """Recompute the scalar bounds on P from the actual P (call after writing P)."""
        self.lo, self.hi = self._min_max()
        if self.lo < self.p_min:
            self._track_floor = True

    def learn(self, gm: FloatArray, lam: FloatArray, target_over_r: FloatArray) -> None:
        """Eqs. (7)–(9): ``P ← P / D``, ``w ← (λ w + q f_targ / r) / D``, q = Γ r² P, D = λ + q.

        When the floor or ceiling bites, (7) uses the clipped P: ``w ← w + Γ r² P (f/r − w)``.

        Args:
            gm: Γ(φ) r² in the rows to update, 0 elsewhere (:meth:`RowSelection.tiled`).
            lam: λ in the rows to update, 1 elsewhere (:attr:`RowSelection.lam`).
            target_over_r: f_targ / r per DOF, shape (n_dofs,).
        """
        q, d, t, w, p = self._q, self._d, self._t, self.w, self.p
        np.multiply(p, gm, out=q)  # q = Γ r² P
        np.add(q, lam, out=d)  # D = λ + q
        np.divide(p, d, out=p)  # (8)
        self._diag_view[...] = target_over_r
        if self._clipped():
            np.multiply(gm, p, out=q)  # the gain Γ r² P with the clipped P
            self._diag.dot(q, out=t)  # gain · f/r
            np.multiply(q, w, out=self._u)  # gain · w
            np.subtract(t, self._u, out=t)
            np.add(w, t, out=w)  # (7) with (9)
            return
        self._diag.dot(q, out=t)  # q f/r
        if self.lam != 1.0:
            np.multiply(lam, w, out=self._u)  # λ w
            np.add(t, self._u, out=t)
        else:
            np.add(t, w, out=t)
        np.divide(t, d, out=w)  # (7) with (9)

    def adapt(self, gm: FloatArray, lam: FloatArray, error_over_r: FloatArray) -> None:
        """Eqs. (7)–(8) with an error e per DOF, the same for every kernel.

        ``w ← w + Γ P r e`` with the updated (and clipped) P, i.e. ``w ← w + (q / D) e / r``.

        Args:
            gm: Γ(φ) r² in the rows to update, 0 elsewhere (:meth:`RowSelection.tiled`).
            lam: λ in the rows to update, 1 elsewhere (:attr:`RowSelection.lam`).
            error_over_r: e / r per DOF, shape (n_dofs,).
        """
        q, d, t, p = self._q, self._d, self._t, self.p
        np.multiply(p, gm, out=q)
        np.add(q, lam, out=d)
        np.divide(p, d, out=p)  # (8)
        if self._clipped():
            np.multiply(gm, p, out=q)  # the gain Γ r² P with the clipped P
        else:
            np.divide(q, d, out=q)  # the same gain, q / D
        self._diag_view[...] = error_over_r
        self._diag.dot(q, out=t)
        np.add(self.w, t, out=self.w)  # (7)

    def mixed(
        self,
        gm: FloatArray,
        lam: FloatArray,
        target_over_r: FloatArray,
        learn_rows: FloatArray,
        other_rows: FloatArray,
        learn_lam: FloatArray,
    ) -> None:
        """:meth:`learn` on some rows and :meth:`adapt` on others, in one pass.

        With t = f_targ / r on the learning rows and e / r on the adapted ones, both forms are
        ``w ← (A w + q t) / D`` with A = λ on the learning rows and A = D on the adapted ones
        (``w + (q / D) t``), and, when the floor or ceiling bites, ``w ← w + g (t − L w)`` with
        the clipped gain g = Γ r² P and L = 1 on the learning rows, 0 elsewhere. The learning
        rows come out bit for bit as from :meth:`learn`; the adapted ones as from :meth:`adapt`
        up to rounding (the clipped form: bit for bit too). P is updated once for all rows.

        Args:
            gm: Γ(φ) r² in the rows to update (both kinds), 0 elsewhere.
            lam: λ in the rows to update, 1 elsewhere.
            target_over_r: f_targ / r or e / r per DOF, shape (n_dofs,).
            learn_rows: L, 1.0 in the learning rows, 0.0 elsewhere, shape (n_dofs, N).
            other_rows: 1 − L.
            learn_lam: L λ.
        """
        q, d, t, w, p, u = self._q, self._d, self._t, self.w, self.p, self._u
        np.multiply(p, gm, out=q)  # q = Γ r² P
        np.add(q, lam, out=d)  # D = λ + q
        np.divide(p, d, out=p)  # (8)
        self._diag_view[...] = target_over_r
        if self._clipped():
            np.multiply(gm, p, out=q)  # the gain with the clipped P
            self._diag.dot(q, out=t)  # gain · t
            np.multiply(learn_rows, w, out=u)
            np.multiply(q, u, out=u)  # gain · L w
            np.subtract(t, u, out=t)
            np.add(w, t, out=w)
            return
        self._diag.dot(q, out=t)  # q t
        np.multiply(d, other_rows, out=u)
        np.add(u, learn_lam, out=u)  # A
        np.multiply(u, w, out=u)
        np.add(t, u, out=t)
        np.divide(t, d, out=w)

    def _clipped(self) -> bool:
        """Apply the floor and ceiling to the new P.

        The scalar bounds decide whether P has to be inspected at all, and on which side: the
        floor only when ``lo`` has fallen below p_min (then min P is read), the ceiling only
        when ``hi`` has risen above p_max (then max P); a side whose bound holds cannot clip
        (its clip would change nothing). Whether P is clipped depends on P alone, so the result
        does not depend on the bounds' history. The inspection allocates nothing
        (:meth:`_min`, :meth:`_max`).

        Returns:
            True if the floor or the ceiling changed P.
        """
        lam = self.lam
        floor = ceiling = False
        if self._track_floor:
            lo = self.lo
            lo_next = lo / (lam + self.r2 * lo)
            if lo_next < lo:
                lo = lo_next
            if lo < self.p_min:
                floor = True
            self.lo = lo
        if lam != 1.0:
            self.hi /= lam
            if self.hi > self.p_max:
                ceiling = True
        clipped = False
        if floor:
            lo = self._min()
            self.lo = max(lo, self.p_min)
            if not lo >= self.p_min:  # NaN too, as min P propagates it
                np.maximum(self.p, self._p_min_full, out=self.p)
                self.hi = max(self.hi, self.p_min)  # still >= max P
                clipped = True
        if ceiling:
            hi = self._max()
            self.hi = min(hi, self.p_max)
            if not hi <= self.p_max:
                np.minimum(self.p, self._p_max_full, out=self.p)
                self.lo = min(self.lo, self.p_max)  # still <= min P
                clipped = True
        return clipped

    def _min(self) -> float:
        """min P (NaN if there is one: argmin gives the first NaN), allocating nothing."""
        flat = self._p_flat
        flat.argmin(out=self._i_min)
        return flat.item(self._i_min.item())

    def _max(self) -> float:
        """max P (NaN if there is one), allocating nothing."""
        flat = self._p_flat
        flat.argmax(out=self._i_max)
        return flat.item(self._i_max.item())

    def _min_max(self) -> tuple[float, float]:
        """(min P, max P): the values of ``p.min()``, ``p.max()`` (NaN too), allocating nothing.

        argmin/argmax give the first NaN if there is one, as min/max propagate it.
        """
        return self._min(), self._max()


# ------------------------------------------------------------------------ gain per period
def mean_activation(width: float, samples: float) -> float:
    """Γ̄, a kernel's mean activation over one period sampled ``samples`` times.

    Γ̄ = (1/n) Σ_k exp( h (cos(2π k / n) − 1) ), k = 0..n−1: the mean of eq. (4) over the phases
    the RLS sees in one period (the same for every kernel while n ≫ N; → I0(h) e^(−h) ≈ 1/√(2πh)
    for large n and h). Computed as the sampled sum, which cannot overflow for any h.
    """
    n = max(round(samples), 1)
    phases = 2.0 * math.pi * np.arange(n) / n
    return float(np.mean(np.exp(width * (np.cos(phases) - 1.0))))


CONTINUOUS_SAMPLES = 4096
"""Samples of one period at which :func:`mean_activation` equals its continuous limit I0(h) e^(−h)
to rounding for every valid h (the kernel's width 1/√h stays above 3 samples up to h = 5e4)."""


def steady_covariance(
    width: float, forgetting: float, p_min: float, p_max: float, r: float = 1.0
) -> float:
    """p̄, the P at which a kernel sits while it is excited once per period.

    p̄ = min( max( p_min, (1 − λ) / (r² Γ̄) ), p_max ),   Γ̄ = I0(h) e^(−h)

    — the floor, or the fixed point of eq. (8) under periodic excitation if that is higher
    (:func:`pass_gain`'s G ≈ r² p̄ n_T Γ̄). Γ̄ is the continuous mean activation (the sampled one of
    any n_T ≫ √h is the same to rounding). 0.05 at the defaults (the floor binds).

    Args:
        width: h of eq. (4).
        forgetting: λ of eq. (8).
        p_min: the lower bound on P.
        p_max: the upper bound on P.
        r: the amplitude r of eq. (3).
    """
    gbar = mean_activation(width, CONTINUOUS_SAMPLES)
    return min(max(p_min, (1.0 - forgetting) / (r * r * gbar)), p_max)


def pass_gain(
    width: float,
    ticks_per_period: float,
    forgetting: float,
    p_min: float,
    p_max: float,
    r: float = 1.0,
) -> float:
    """G, the share of an external error one kernel's weight takes up in one period.

    In mode "adapt" every tick adds Γi Pi r e to wi (eq. (7)). Over one period of n_T ticks a
    kernel collects

        G = Σk Γi(φk) Pk r²                                               (dimensionless)

    of a constant error e (in forcing units, through f = r Σ ψ w), and so does the forcing term,
    which averages neighbouring kernels. Pk is the periodic steady state of (8) with the floor and
    ceiling, computed here for one kernel sampled n_T times per period. While a kernel is excited
    its P sits at p̄ = min(max(p_min, (1 − λ)/(r² Γ̄)), p_max) — the floor, or the fixed point of
    (8) under periodic excitation if that is higher — so that

        G ≈ r² p̄ n_T Γ̄                       (Γ̄ from :func:`mean_activation`)

    (1.264 for N = 25, h = 62.5, n_T = 500, p_min = 0.05, λ = 0.9995; the exact G is 1.7 % higher,
    from the wind-up of P between passes, 4.7 % at n_T = 1500). A constant forcing change Δf moves
    the DMP's steady output by Δf / (αz βz), so a constant error e moves it by G e / (αz βz) per
    period.

    Args:
        width: h of eq. (4).
        ticks_per_period: n_T = T · task rate = 2π / (Ω dt) (rounded to whole ticks).
        forgetting: λ of eq. (8).
        p_min: the lower bound on P.
        p_max: the upper bound on P.
        r: the amplitude r of eq. (3).

    Raises:
        ConfigError: when λ = 1 and p_min = 0 (P decays to 0: the weights would stop adapting).
    """
    if forgetting >= 1.0 and p_min <= 0.0:
        raise ConfigError(
            "dmp.p_min must be > 0 or dmp.forgetting < 1 for an adapting law (P would reach 0)"
        )
    n = max(round(ticks_per_period), 1)
    r2 = r * r
    # one kernel, from the far side of the circle (phase π from its centre)
    gamma_r2 = (
        r2 * np.exp(width * (np.cos(math.pi + 2.0 * math.pi * np.arange(n) / n) - 1.0))
    ).tolist()
    p = p_max
    total = 0.0
    for _ in range(1000):
        start, total = p, 0.0
        for q in gamma_r2:  # p = min(max(p / (λ + q p), p_min), p_max), without the calls
            x = p / (forgetting + q * p)
            x = p_min if p_min > x else x
            p = p_max if p_max < x else x
            total += q * p
        if abs(p - start) <= 1e-12 * p:
            break
    return total
