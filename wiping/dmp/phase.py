"""Phase sources for the periodic DMP: eq. (5) and an adaptive frequency oscillator.

A phase source owns the phase φ and the frequency Ω that all DOFs of a DMP share. The phase
is kept **wrapped** to [0, 2π); :attr:`PhaseSource.period_index` counts the completed periods
(the wraps), so the unwrapped phase is ``2π · period_index + phase``.

- :class:`ConstantPhase`: eq. (5), dφ/dt = Ω with Ω constant (settable).
- :class:`AdaptiveFrequencyOscillator`: the adaptive frequency oscillator of Righetti and
  Ijspeert as combined with an adaptive Fourier series by Gams, Petrič et al. (2009, 2011),
  which estimates Ω and φ from a periodic input u(t)::

      dφ/dt  = Ω − K e sin φ
      dΩ/dt  = −K e sin φ
      e      = u/s − ŷ,      ŷ = Σ_{c=0..M} ( αc cos(cφ) + βc sin(cφ) )
      dαc/dt = η e cos(cφ),  dβc/dt = η e sin(cφ)

  (K coupling, η learning rate, M harmonics, s the input scale). Once the series represents
  the input, e → 0 and Ω stops changing: the frequency is locked. Integrated with explicit
  Euler; Ω is kept within [omega_min, omega_max]. The constant term α0 starts at the first
  input sample, so an offset (a stroke about x = 0.55 m) causes no start-up transient.

  Choosing the gains: they act on the normalised input u/s, so set s to the amplitude.
  The defaults (K = 20, η = 1, M = 1) lock a sinusoid anywhere in 0.3–1.5 Hz from a 0.67 Hz
  guess within 20 s. With M = 1 the harmonics of a non-sinusoidal input stay in e and make
  Ω ripple by about K a_m / (2 ω²) (a_m the relative harmonic amplitude); for such inputs use
  M >= 2 and smaller gains (K = 5, η = 0.5, M = 4 locks the two-harmonic stroke at 0.5 Hz
  to 0.3 % within 20 s), at the price of a narrower capture range.

  :meth:`AdaptiveFrequencyOscillator.freeze_series` stops the series' learning (η = 0): the
  series is then a fixed template, and the oscillator a phase-locked loop that follows a change
  of the input's frequency while keeping its phase offset to the input. Averaged over a period,
  with ε the phase error and k = K α1 / 2, it obeys ε'' + k ε' + k ε = 0 (``docs/method.md``,
  section 11).

Every source supports :meth:`PhaseSource.get_state` / :func:`phase_source_from_state`, which
restore it exactly (bit for bit), so a DMP can be saved and resumed.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass, replace
from typing import Any, ClassVar

import numpy as np

from wiping.errors import ConfigError
from wiping.util.validation import (
    check_finite,
    check_int,
    check_positive,
    check_range,
)

TWO_PI = 2.0 * math.pi
MAX_HARMONICS = 50
"""Largest number of harmonics M of the oscillator's Fourier series."""


class PhaseSource(ABC):
    """Base class: a wrapped phase φ ∈ [0, 2π), a period counter and a frequency Ω > 0."""

    kind: ClassVar[str] = ""

    def __init__(self, omega: float, phase: float = 0.0) -> None:
        self._omega = check_positive("omega", omega)
        self._phase = 0.0
        self._period = 0
        self._set_phase(check_finite("phase", phase))

    # ------------------------------------------------------------------ properties
    @property
    def phase(self) -> float:
        """φ, wrapped to [0, 2π)."""
        return self._phase

    @property
    def period_index(self) -> int:
        """Completed periods: the number of times φ wrapped past 2π (minus wraps below 0)."""
        return self._period

    @property
    def phase_unwrapped(self) -> float:
        """2π · period_index + φ."""
        return TWO_PI * self._period + self._phase

    @property
    def omega(self) -> float:
        """Ω in rad/s."""
        return self._omega

    @omega.setter
    def omega(self, value: float) -> None:
        v = check_positive("omega", value)
        self.check_omega(v)
        self._omega = v

    def check_omega(self, omega: float) -> None:
        """Raise ConfigError if this source cannot take ``omega`` as its Ω (checks nothing else).

        The bounds a subclass puts on Ω (the oscillator's [omega_min, omega_max]); none here. The
        :attr:`omega` setter applies it, and a caller can ask first, before it changes anything
        else (:meth:`~wiping.dmp.primitive.PeriodicDMP.fit_batch`).
        """
        _ = omega

    # ------------------------------------------------------------------ dynamics
    @abstractmethod
    def step(self, dt: float, signal: float | None = None) -> None:
        """Advance φ (and Ω) by ``dt`` seconds; ``signal`` is the input u(t) at the old time."""

    def reset(self, phase: float = 0.0, omega: float | None = None) -> None:
        """Set φ (wrapped) and, when given, Ω; the period counter restarts at 0."""
        self._period = 0
        self._set_phase(check_finite("phase", phase))
        if omega is not None:
            self.omega = omega

    def _set_phase(self, phase: float) -> None:
        """φ ← phase wrapped to [0, 2π); the wraps are added to the period counter."""
        k = math.floor(phase / TWO_PI)
        phi = phase - TWO_PI * k
        if phi < 0.0:  # phase/2π rounded up to an integer
            phi += TWO_PI
            k -= 1
        if phi >= TWO_PI:  # rounding just below a multiple of 2π
            phi = 0.0
            k += 1
        self._phase = phi
        self._period += int(k)

    def _advance(self, dphi: float) -> None:
        phi = self._phase + dphi
        if 0.0 <= phi < TWO_PI:
            self._phase = phi
        else:
            self._set_phase(phi)

    # ------------------------------------------------------------------ state
    def get_state(self) -> dict[str, Any]:
        """A JSON-ready dict that :func:`phase_source_from_state` turns back into this source."""
        return {
            "kind": self.kind,
            "phase": self._phase,
            "period_index": self._period,
            "omega": self._omega,
        }

    def _restore_common(self, state: dict[str, Any]) -> None:
        phase = check_finite("phase", state["phase"])
        if not 0.0 <= phase < TWO_PI:
            raise ConfigError(f"phase must be in [0, 2π), got {phase:g}")
        self._phase = phase
        self._period = check_int("period_index", state["period_index"], -(2**62))
        self._omega = check_positive("omega", state["omega"])


class ConstantPhase(PhaseSource):
    """Eq. (5): dφ/dt = Ω, Ω constant (but settable, e.g. after a batch fit)."""

    kind: ClassVar[str] = "constant"

    def __init__(self, omega: float, phase: float = 0.0) -> None:
        super().__init__(omega, phase)

    def step(self, dt: float, signal: float | None = None) -> None:
        """φ ← φ + Ω dt (wrapped); ``signal`` is ignored."""
        self._advance(self._omega * dt)

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> ConstantPhase:
        """Inverse of :meth:`get_state`."""
        src = cls(1.0)
        src._restore_common(state)
        return src


@dataclass(frozen=True)
class AFOParams:
    """Parameters of :class:`AdaptiveFrequencyOscillator`.

    This is also the ``dmp.afo`` section of a scenario (used with ``dmp.phase_source =
    "afo"``): every default and range here is the scenario's.

    Attributes:
        coupling: K > 0 (1/s per unit of normalised input).
        learning_rate: η >= 0 of the Fourier series (1/s). η = 0 keeps the series fixed: with
            the series at zero that is Righetti and Ijspeert's oscillator driven by the input
            itself; with a learned series it is a fixed template the oscillator locks to
            (:meth:`AdaptiveFrequencyOscillator.freeze_series`).
        n_harmonics: M in [1, 50], harmonics of the series (plus the constant term). M = 1 is
            the robust default (locks a sinusoid between 0.3 and 1.5 Hz from 0.67 Hz within
            20 s); higher M removes the frequency ripple that the harmonics of a non-sinusoidal
            input cause once locked, but makes locking from far away slower.
        input_scale: s in [1e-6, 1e6], the input is divided by it: set it to the signal's
            amplitude so that K and η mean the same for a 0.1 m stroke and a 1 rad joint swing.
        omega_min, omega_max: bounds on Ω (rad/s), 0.001 <= omega_min < omega_max <= 1e4.
    """

    coupling: float = 20.0
    learning_rate: float = 1.0
    n_harmonics: int = 1
    input_scale: float = 1.0
    omega_min: float = 0.05 * TWO_PI
    omega_max: float = 4.0 * TWO_PI

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "coupling", check_range("coupling", self.coupling, 0.0, 1e4, lo_open=True))
        set_(self, "learning_rate", check_range("learning_rate", self.learning_rate, 0.0, 1e4))
        set_(self, "n_harmonics", check_int("n_harmonics", self.n_harmonics, 1, MAX_HARMONICS))
        set_(self, "input_scale", check_range("input_scale", self.input_scale, 1e-6, 1e6))
        lo = check_range("omega_min", self.omega_min, 1e-3, 1e4)
        hi = check_range("omega_max", self.omega_max, 1e-3, 1e4)
        if hi <= lo:
            raise ConfigError(f"omega_max must be > omega_min ({lo:g}), got {hi:g}")
        set_(self, "omega_min", lo)
        set_(self, "omega_max", hi)


class AdaptiveFrequencyOscillator(PhaseSource):
    """Adaptive frequency oscillator with an adaptive Fourier series (see module docstring).

    ``omega`` is the initial frequency guess (rad/s). ``step(dt, signal)`` advances by one
    explicit Euler step driven by the input sample; ``step(dt, None)`` free-runs at the
    current Ω without adapting (e.g. after the demonstration).
    """

    kind: ClassVar[str] = "afo"

    def __init__(self, omega: float, params: AFOParams | None = None, phase: float = 0.0) -> None:
        self.params = AFOParams() if params is None else params
        super().__init__(omega, phase)
        self.check_omega(self._omega)
        m = self.params.n_harmonics + 1
        self._harm = np.arange(m, dtype=float)
        self.alpha = np.zeros(m)
        self.beta = np.zeros(m)
        self._arg = np.zeros(m)
        self._cos = np.zeros(m)
        self._sin = np.zeros(m)
        self.last_error = 0.0
        self._primed = False  # the constant term is set from the first input sample

    def check_omega(self, omega: float) -> None:
        """ConfigError unless omega_min <= ``omega`` <= omega_max."""
        p = self.params
        if not p.omega_min <= omega <= p.omega_max:
            raise ConfigError(
                f"omega must be in [{p.omega_min:g}, {p.omega_max:g}] (AFO bounds), got {omega:g}"
            )

    def freeze_series(self) -> None:
        """Stop learning the Fourier series (η = 0 from now on); φ and Ω keep adapting.

        The learned series becomes a fixed template of the input. Locked to it, the oscillator
        is a phase-locked loop: e = u/s − ŷ(φ) vanishes only where the input's shape meets the
        template, so after a change of the input's frequency φ returns to the same offset from
        the input's own phase as before (a learning series would absorb part of the phase
        change instead, and the offset would move). What a DMP learned on φ then stays aligned
        with the input.
        """
        self.params = replace(self.params, learning_rate=0.0)

    def estimate(self) -> float:
        """ŷ · s: the Fourier series' estimate of the input at the current phase."""
        np.multiply(self._harm, self._phase, out=self._arg)
        np.cos(self._arg, out=self._cos)
        np.sin(self._arg, out=self._sin)
        y = float(self.alpha @ self._cos + self.beta @ self._sin)
        return y * self.params.input_scale

    def step(self, dt: float, signal: float | None = None) -> None:
        """One explicit Euler step of the oscillator, the frequency and the series."""
        if signal is None:
            self._advance(self._omega * dt)
            return
        p = self.params
        phi = self._phase
        np.multiply(self._harm, phi, out=self._arg)
        np.cos(self._arg, out=self._cos)
        np.sin(self._arg, out=self._sin)
        u = float(signal) / p.input_scale
        if not self._primed and math.isfinite(u):
            self.alpha[0] = u  # start the series at the input's level: no offset transient
            self._primed = True
        e = u - float(self.alpha @ self._cos + self.beta @ self._sin)
        if not math.isfinite(e):
            raise ConfigError(f"signal must be finite, got {float(signal):g}")
        self.last_error = e
        gain = dt * p.learning_rate * e
        self.alpha += gain * self._cos
        self.beta += gain * self._sin
        c = p.coupling * e * math.sin(phi)
        omega = self._omega
        self._omega = min(max(omega - dt * c, p.omega_min), p.omega_max)
        self._advance(dt * (omega - c))

    def get_state(self) -> dict[str, Any]:
        """State plus the series' coefficients and the parameters (JSON-ready)."""
        state = super().get_state()
        state["alpha"] = self.alpha.tolist()
        state["beta"] = self.beta.tolist()
        state["primed"] = self._primed
        state["params"] = asdict(self.params)
        return state

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> AdaptiveFrequencyOscillator:
        """Inverse of :meth:`get_state`."""
        params = AFOParams(**state["params"])
        src = cls(params.omega_min, params)
        src._restore_common(state)
        src.check_omega(src._omega)
        m = params.n_harmonics + 1
        for name in ("alpha", "beta"):
            arr = np.asarray(state[name], dtype=float)
            if arr.shape != (m,):
                raise ConfigError(f"{name} must have {m} elements, got {arr.size}")
            if not np.all(np.isfinite(arr)):
                raise ConfigError(f"{name} must be finite")
            getattr(src, name)[:] = arr
        src._primed = bool(state.get("primed", True))
        return src


_KINDS: dict[str, Any] = {
    ConstantPhase.kind: ConstantPhase,
    AdaptiveFrequencyOscillator.kind: AdaptiveFrequencyOscillator,
}


def make_phase_source(
    kind: str, afo: AFOParams, omega: float | None, phase: float, source: PhaseSource | None
) -> PhaseSource:
    """The phase source of a new DMP: ``source`` reset to ``phase`` (and ``omega``, if given), or
    the one ``kind`` names (``"afo"`` with ``afo``, else constant) at ``omega`` and ``phase``."""
    if source is None:
        if omega is None:
            raise ConfigError("omega must be > 0, got None")
        if kind == "afo":
            return AdaptiveFrequencyOscillator(omega, afo, phase)
        return ConstantPhase(omega, phase)
    if not isinstance(source, PhaseSource):
        raise ConfigError(f"phase_source must be a PhaseSource, got {type(source).__name__}")
    source.reset(phase, omega)
    return source


def phase_source_from_state(state: dict[str, Any]) -> PhaseSource:
    """Rebuild a phase source from :meth:`PhaseSource.get_state` (ConfigError if invalid)."""
    kind = state.get("kind")
    cls = _KINDS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        opts = ", ".join(repr(k) for k in _KINDS)
        raise ConfigError(f"phase source kind must be one of {opts}, got {kind!r}")
    try:
        src: PhaseSource = cls.from_state(state)
    except KeyError as exc:
        raise ConfigError(f"phase source state lacks {exc.args[0]!r}") from None
    return src
