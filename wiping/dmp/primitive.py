"""The periodic dynamic movement primitive: n DOFs, one phase, online learning, eqs. (1)–(9).

For every DOF j (all DOFs share φ and Ω; g, y, z, f are per DOF)::

    (1)  dz/dt   = Ω ( αz ( βz (g − y) − z ) + f(φ) + d )     d: optional coupling, eq. (15)
    (2)  dy/dt   = Ω z                                           ẏ = Ω z
    (3)  f(φ)    = r Σi Γi(φ) wi / Σi Γi(φ)
    (4)  Γi(φ)   = exp( hi (cos(φ − ci) − 1) )
    (5)  dφ/dt   = Ω                                             (or an adaptive oscillator)

Learning, per DOF and kernel, recursive least squares with forgetting λ
(:mod:`wiping.dmp.learning`, :mod:`wiping.dmp.rls`)::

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
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wiping.dmp import batch
from wiping.dmp.inputs import check_rate, n_dofs_of
from wiping.dmp.kernels import KernelBank
from wiping.dmp.learning import Mode, OnlineLearner
from wiping.dmp.params import DMPParams
from wiping.dmp.phase import PhaseSource, make_phase_source, phase_source_from_state
from wiping.dmp.state import DMPState
from wiping.dmp.state_file import read_state, write_state
from wiping.dmp.transformation import TransformationSystem
from wiping.errors import ConfigError, StateFileError
from wiping.util.validation import check_positive, check_vector

FloatArray = NDArray[np.float64]
_INF = math.inf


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
            :class:`~wiping.dmp.phase.ConstantPhase` or an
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
        n = n_dofs_of(goal)
        self._n = n
        self._phase_source = make_phase_source(
            params.phase_source, params.afo, omega, phase, phase_source
        )
        self._r = params.r
        self._init_weights(params, n)
        self._bank = KernelBank(params.n_kernels, params.width)
        self._system = TransformationSystem(params, self._wa, self._bank)
        self._y = self._system.y
        self._z = self._system.z
        kg = self._system.goal_term
        self._learner = OnlineLearner(params, self._wa, self._P, self._bank, kg, self._r)
        self._rls = self._learner.rls
        self._init_views(n)
        self.goal = goal
        self._y[:] = self._goal if y0 is None else check_vector("y0", y0, n)

    def _init_weights(self, params: DMPParams, n: int) -> None:
        """w, P and g."""
        nk = params.n_kernels
        self._wa = np.ones((n + 1, nk))  # rows 0..n-1: weights w; row n: ones (gives Σ Γ)
        self._w = self._wa[:n]
        self._w[:] = 0.0
        self._P = np.full((n, nk), params.p_init)
        self._goal = np.zeros(n)

    def _init_views(self, n: int) -> None:
        """The read-only views the properties hand out."""
        self._yd = np.zeros(n)
        self._y_ro = _readonly(self._y)
        self._z_ro = _readonly(self._z)
        self._yd_ro = _readonly(self._yd)
        self._w_ro = _readonly(self._w)
        self._P_ro = _readonly(self._P)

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
        self._learner.set_amplitude(self._r)

    @property
    def modes(self) -> tuple[str, ...]:
        """The mode of every DOF: "learn", "adapt" or "repeat"."""
        return self._learner.modes

    def _refresh_goal_terms(self) -> None:
        self._system.set_goal(self._goal)
        self._learner.goal_changed()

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
        self,
        dt: float,
        coupling: ArrayLike | None = None,
        signal: float | None = None,
        rate: float = 1.0,
    ) -> FloatArray:
        """Integrate eqs. (1), (2) and (5) over ``dt`` seconds.

        f is evaluated at the current φ and held over the step; the transformation system
        is advanced with the configured integrator, then the phase source (with the input
        sample ``signal`` if it is an adaptive oscillator).

        Args:
            dt: time step (s), > 0.
            coupling: optional d per DOF, added inside Ω(...) of eq. (1) (eq. (15)).
            signal: input u(t) for an adaptive phase source (ignored by ConstantPhase).
            rate: s in (0, 1], the share of Ω the phase is executed at (temporal coupling,
                :mod:`wiping.control.governor`): (1), (2), (5) advance by s Ω dt of phase, the
                same path s times slower, Ω unchanged (the executed ẏ is s :attr:`yd`); 1 with
                a ``signal``.

        Returns:
            y after the step: a read-only view of the live state (valid until the next
            step; copy it to keep it).

        Raises:
            ConfigError: ``dt`` not positive, ``rate`` outside (0, 1] or not 1 with a signal.
        """
        if not 0.0 < dt < _INF:
            check_positive("dt", dt)
        if rate != 1.0:
            dt = dt * check_rate(rate, signal)
        src = self._phase_source
        self._system.advance(src.omega * dt, src.phase, self._r, coupling)  # (1)–(4)
        src.step(dt, signal)  # (5)
        return self._y_ro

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
        src = self._phase_source
        self._learner.learn(src.phase, src.omega, y_ref, yd_ref, ydd_ref)

    def update_from_error(self, e: ArrayLike) -> None:
        """One RLS update, eqs. (7)–(8), with an external error e per DOF (same for all kernels).

        The hook for the Direct (14), Diff (16) and coaching (17) laws: for every DOF in
        mode "adapt", wi ← wi + Γi Pi r e with Pi updated by (8). Other DOFs are untouched.

        Args:
            e: error per DOF (forcing units).

        Raises:
            ConfigError: ``e`` of the wrong length or not finite (NaN/inf).
        """
        self._learner.adapt(self._phase_source.phase, e)

    def update(
        self,
        y_ref: ArrayLike,
        yd_ref: ArrayLike,
        ydd_ref: ArrayLike,
        e: ArrayLike,
        rate: float = 1.0,
    ) -> None:
        """One RLS update of every DOF by its mode, at the current phase.

        DOFs in "learn" learn the reference through eqs. (6)–(9)
        (:meth:`learn_from_reference`), DOFs in "adapt" take the external error ``e`` through
        eqs. (7)–(8) (:meth:`update_from_error`), DOFs in "repeat" are left alone. Every
        argument has one entry per DOF; the entries a DOF's mode does not use are ignored but
        must be finite. With DOFs in both modes the two updates are done in one pass over the
        kernels (:meth:`~wiping.dmp.rls.KernelRLS.mixed`; the same numbers up to rounding).

        ``rate`` is the phase-rate scale s the phase is executed at (:meth:`step`): a reference
        given in time at that rate is converted to phase with s Ω in eq. (6) (ẏ/(s Ω),
        ÿ/(s Ω)²), so that the DOF learns the same path in phase however fast it is executed.
        """
        src = self._phase_source
        omega = src.omega if rate == 1.0 else src.omega * check_rate(rate, None)
        self._learner.update(src.phase, omega, y_ref, yd_ref, ydd_ref, e)

    def set_error_footprint(self, dofs: Iterable[int], spread_rad: float | None) -> None:
        """Spread the external error of ``dofs`` over the kernels with a wider activation.

        The update (7)–(8) of those DOFs then uses a von Mises window of standard deviation about
        σ around the current phase in place of Γi(φ), scaled to the same total gain: eq. (7b),
        :meth:`OnlineLearner.set_error_footprint <wiping.dmp.learning.OnlineLearner.
        set_error_footprint>`. Used by force coaching (``gains.force_coaching.spread_rad``).

        Args:
            dofs: the DOFs.
            spread_rad: σ in rad, in (0, π]; ``None`` removes the footprint (plain eq. (7)).

        Raises:
            ConfigError: a DOF out of range or σ outside (0, π].
        """
        self._learner.set_error_footprint(dofs, spread_rad)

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
        self._learner.restart(dofs, mode, p)

    def steady_covariance(self) -> float:
        """p̄ = min(max(p_min, (1 − λ)/(r² Γ̄)), p_max), the P an excited kernel of this DMP sits at
        (:func:`wiping.dmp.rls.steady_covariance`, with the current amplitude r)."""
        return self._learner.steady_covariance()

    def set_mode(self, dof_or_dofs: int | Iterable[int], mode: Mode | str) -> None:
        """Put one DOF or several in ``mode``.

        Args:
            dof_or_dofs: a DOF index or several.
            mode: "learn", "adapt" or "repeat" (frozen).

        Raises:
            ConfigError: an unknown mode or a DOF out of range (then nothing changes).
        """
        self._learner.set_mode(dof_or_dofs, mode)

    # ================================================================== direct access
    def set_weights(self, weights: ArrayLike, P: ArrayLike | None = None) -> None:
        """Overwrite w (and optionally P).

        Args:
            weights: w, shape (n_dofs, N), finite.
            P: the covariances, shape (n_dofs, N), within [p_min, p_max]; ``None`` keeps P.

        Raises:
            ConfigError: a wrong shape, non-finite weights or P out of its bounds.
        """
        self._learner.set_weights(weights, P)

    def reset_state(self, y: ArrayLike | None = None, z: ArrayLike | None = None) -> None:
        """Set y and z; weights and phase are kept.

        Args:
            y: the position per DOF (default: the goal).
            z: the scaled velocity per DOF (default: 0).
        """
        self._y[:] = self._goal if y is None else check_vector("y", y, self._n)
        self._z[:] = 0.0 if z is None else check_vector("z", z, self._n)

    # ================================================================== batch fit
    fit_batch = batch.fit_demonstration  # a method: this DMP is its first argument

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
            modes=self._learner.modes,
            phase_source=self._phase_source.get_state(),
        )

    @classmethod
    def from_state(cls, state: DMPState, where: str = "DMP state") -> PeriodicDMP:
        """A DMP that continues exactly from ``state``.

        Args:
            state: a snapshot (:meth:`state` or :func:`~wiping.dmp.state_file.read_state`).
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
        dmp.amplitude = state.amplitude
        dmp.reset_state(state.y, state.z)
        dmp.set_weights(state.weights, state.P)
        dmp._learner.set_modes(state.modes)
        return dmp

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`state` to ``path`` (:func:`~wiping.dmp.state_file.write_state`).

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
