"""Configuration of a periodic DMP, eqs. (1)–(9) (see ``docs/method.md``).

All DOFs of one :class:`~wiping.dmp.primitive.PeriodicDMP` share these numbers and one
phase φ; the number of DOFs is that of the DMP's goal vector. The transformation system,
for every DOF, is::

    (1)  dz/dt = Ω ( αz ( βz (g − y) − z ) + f(φ) )
    (2)  dy/dt = Ω z
    (3)  f(φ)  = r · Σ Γi(φ) wi / Σ Γi(φ)
    (4)  Γi(φ) = exp( hi (cos(φ − ci) − 1) ),   hi = width_factor · N

and the weights are learned by recursive least squares with forgetting λ, eqs. (6)–(9),
with the covariance P of every kernel kept in ``[p_min, p_max]``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

from wiping.dmp.phase import AFOParams
from wiping.errors import ConfigError
from wiping.util.validation import (
    check_choice,
    check_finite,
    check_int,
    check_range,
)

Integrator = Literal["euler", "exact"]
LearningError = Literal["local", "global"]
PhaseSourceKind = Literal["constant", "afo"]

INTEGRATORS: tuple[str, ...] = ("euler", "exact")
LEARNING_ERRORS: tuple[str, ...] = ("local", "global")
PHASE_SOURCES: tuple[str, ...] = ("constant", "afo")


@dataclass(frozen=True)
class DMPParams:
    """Parameters of an n-DOF periodic DMP; validated on construction.

    This is also the ``dmp`` section of a scenario: every default and range here is the
    scenario's.

    Attributes:
        n_kernels: N, in [2, 500], the number of von Mises kernels (>= 2), centres ci = 2π(i−1)/N.
        alpha_z: αz of eq. (1), in [0.01, 1000].
        beta_z: βz of eq. (1), in [0.0025, 1000]; ``None`` gives αz/4 (critical damping).
        width_factor: hi = width_factor · N for every kernel, eq. (4), in (0, 100] (the
            group's default 2.5).
        r: amplitude r of eq. (3), in [0.001, 1000] (the weights are f / r); the DMP's initial
            :attr:`PeriodicDMP.amplitude`.
        forgetting: λ in (0, 1] of eq. (8). λ = 1 never forgets. Scale it with the sample
            rate: (1 − λ)·(samples per period) ≈ 0.25–0.5, e.g. 0.9995 at 500 Hz and T = 2 s.
        p_init: Pi(0), in (0, 1000], the initial covariance of every kernel.
        p_min: floor on P, in [0, p_init]: with λ = 1 (or long excitation) P would decay
            towards 0 and learning/adaptation would stall; the floor keeps it alive. The
            default 0.05 lies above RLS's own fixed point (1 − λ)/r² (5e-4 at the default λ),
            so during adaptation every kernel keeps a gain of at least 0.05: the force laws'
            gains are tuned with it.
        p_max: ceiling on P, in [p_init, 1e12]; ``None`` gives p_init. With λ < 1 the P of a kernel
            that is not excited grows as λ^-n (wind-up); the ceiling bounds the gain.
        integrator: ``"euler"`` (semi-implicit Euler: z first, then y with the new z) or
            ``"exact"`` (exact step of the linear system (1)–(2) with f held constant over
            the step, zero-order hold).
        learning_error: ``"local"`` (the paper's eq. (9), e_i = f_targ − r wi, a different
            error for every kernel: locally weighted regression) or ``"global"`` (not in the
            paper: e = f_targ − f(φ), the same error for every kernel, which removes the
            smoothing bias of locally weighted regression; see :mod:`wiping.dmp.rls`).
        phase_source: what drives φ and Ω, eq. (5), when a DMP is built without an explicit
            phase source: ``"constant"`` (:class:`~wiping.dmp.phase.ConstantPhase`, Ω as
            given) or ``"afo"`` (an :class:`~wiping.dmp.phase.AdaptiveFrequencyOscillator`
            with the parameters ``afo``, starting from the given Ω, which then estimates Ω
            from the input passed to :meth:`~wiping.dmp.primitive.PeriodicDMP.step`).
        afo: the oscillator's parameters (used with ``phase_source = "afo"``).
    """

    n_kernels: int = 25
    alpha_z: float = 8.0
    beta_z: float | None = None
    width_factor: float = 2.5
    r: float = 1.0
    forgetting: float = 0.9995
    p_init: float = 1.0
    p_min: float = 0.05
    p_max: float | None = None
    integrator: Integrator | str = "euler"
    learning_error: LearningError | str = "local"
    phase_source: PhaseSourceKind | str = "constant"
    afo: AFOParams = field(default_factory=AFOParams)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "n_kernels", check_int("n_kernels", self.n_kernels, 2, 500))
        alpha = check_range("alpha_z", self.alpha_z, 0.01, 1000.0)
        set_(self, "alpha_z", alpha)
        if self.beta_z is None:
            beta = alpha / 4.0
        else:
            beta = check_range("beta_z", self.beta_z, 0.0025, 1000.0)
        set_(self, "beta_z", beta)
        set_(
            self,
            "width_factor",
            check_range("width_factor", self.width_factor, 0.0, 100.0, lo_open=True),
        )
        set_(self, "r", check_range("r", self.r, 0.001, 1000.0))
        lam = check_range("forgetting", self.forgetting, 0.0, 1.0, lo_open=True)
        set_(self, "forgetting", lam)
        p_init = check_range("p_init", self.p_init, 0.0, 1000.0, lo_open=True)
        set_(self, "p_init", p_init)
        p_min = check_finite("p_min", self.p_min)
        if not 0.0 <= p_min <= p_init:
            raise ConfigError(f"p_min must be in [0, p_init ({p_init:g})], got {p_min:g}")
        set_(self, "p_min", p_min)
        if self.p_max is None:
            p_max = p_init
        else:
            p_max = check_finite("p_max", self.p_max)
            if not p_init <= p_max <= 1e12:
                raise ConfigError(f"p_max must be in [p_init ({p_init:g}), 1e+12], got {p_max:g}")
        set_(self, "p_max", p_max)
        check_choice("integrator", self.integrator, INTEGRATORS)
        check_choice("learning_error", self.learning_error, LEARNING_ERRORS)
        check_choice("phase_source", self.phase_source, PHASE_SOURCES)
        if not isinstance(self.afo, AFOParams):
            raise ConfigError(f"afo must be an AFOParams, got {type(self.afo).__name__}")

    # ----------------------------------------------------------------- derived numbers
    @property
    def beta(self) -> float:
        """βz as a float (never ``None`` after validation)."""
        assert self.beta_z is not None
        return self.beta_z

    @property
    def p_ceiling(self) -> float:
        """p_max as a float (never ``None`` after validation)."""
        assert self.p_max is not None
        return self.p_max

    @property
    def width(self) -> float:
        """hi = width_factor · N of eq. (4), the same for every kernel."""
        return self.width_factor * self.n_kernels

    @property
    def stiffness(self) -> float:
        """αz βz, the spring constant of eq. (1) in the phase time s = Ω t."""
        return self.alpha_z * self.beta

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (JSON-ready) of the validated fields."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DMPParams:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"DMPParams got unknown keys {unknown}")
        values = dict(data)
        afo = values.get("afo")
        if isinstance(afo, dict):
            bad = sorted(set(afo) - set(AFOParams.__dataclass_fields__))
            if bad:
                raise ConfigError(f"DMPParams got unknown keys {['afo.' + k for k in bad]}")
            values["afo"] = AFOParams(**afo)
        return cls(**values)


def euler_step_limit(params: DMPParams) -> float:
    """Largest τ = Ω·dt for which the semi-implicit Euler step of (1)–(2) is stable.

    The step matrix is ``[[1 − τ²K, τ(1 − τα)], [−τK, 1 − τα]]`` (K = αz βz), with
    determinant 1 − τα and trace 2 − τα − τ²K. Both eigenvalues lie inside the unit circle
    iff 0 < τα < 2 and τ²K < 4 − 2τα. Returns the bound on τ (exclusive).
    """
    a = params.alpha_z
    k = params.stiffness
    # τ²K + 2ατ − 4 < 0  →  τ < (−α + sqrt(α² + 4K)) / K
    tau_trace = (-a + math.sqrt(a * a + 4.0 * k)) / k
    return min(2.0 / a, tau_trace)
