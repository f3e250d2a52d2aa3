"""The transformation system of the periodic DMP, eqs. (1)–(4): y and z of every DOF and its step.

For every DOF j (all DOFs share φ and Ω; g, y, z, f are per DOF)::

    (1)  dz/dt   = Ω ( αz ( βz (g − y) − z ) + f(φ) + d )     d: optional coupling, eq. (15)
    (2)  dy/dt   = Ω z                                           ẏ = Ω z
    (3)  f(φ)    = r Σi Γi(φ) wi / Σi Γi(φ)
    (4)  Γi(φ)   = exp( hi (cos(φ − ci) − 1) )

f (at the φ the step starts from) and d are held over a step of τ = Ω dt, so the step of every
DOF is ``[y, z] ← S(τ) [y, z, f + αz βz g + d]`` with the 2×3 matrix S of the configured
integrator (:func:`~wiping.dmp.integrators.step_matrix`). All DOFs are advanced by one matrix
product in preallocated buffers: the step allocates nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wiping.dmp.inputs import DofVectors
from wiping.dmp.integrators import step_matrix
from wiping.dmp.kernels import KernelBank
from wiping.dmp.params import DMPParams, euler_step_limit
from wiping.errors import ConfigError

FloatArray = NDArray[np.float64]


class TransformationSystem:
    """y and z of n DOFs and their step, eqs. (1)–(4) (module docstring).

    Args:
        params: the DMP's configuration (αz, βz, the integrator).
        weights_and_ones: (n_dofs + 1, N): rows 0..n−1 the DMP's weights w, row n ones, so that
            one product gives Σ Γ w per DOF and Σ Γ (read at every step, never written).
        bank: the DMP's kernel bank, evaluated here at the phase of the step.

    Attributes:
        y: the position per DOF, (n_dofs,), the live state (writable).
        z: the scaled velocity ẏ/Ω per DOF, (n_dofs,), the live state (writable).
        goal_term: αz βz g per DOF (:meth:`set_goal`; read-only for others).
    """

    def __init__(self, params: DMPParams, weights_and_ones: FloatArray, bank: KernelBank) -> None:
        n = weights_and_ones.shape[0] - 1
        self._n = n
        self._wa = weights_and_ones
        self._bank = bank
        self._alpha = params.alpha_z
        self._k = params.stiffness
        self._integrator = params.integrator
        self._tau_max = euler_step_limit(params) if params.integrator == "euler" else math.inf
        # rows y, z, u' of the step (see advance()); column n is a spare that carries Σ Γ
        self._xa = np.zeros((3, n + 1))
        self.y = self._xa[0, :n]
        self.z = self._xa[1, :n]
        self._xs = self._xa[:2]
        self._u = self._xa[2]
        self._S = np.zeros((2, 3))  # S(τ) of the integrator
        self._Ss = np.zeros((2, 3))  # S with its input column scaled by r / Σ Γ
        self._tau = math.nan
        self._xn = np.zeros((2, n + 1))
        self._c = np.zeros((2, n + 1))  # S[:, 2] ⊗ αz βz g (the goal's share of the input)
        self._cd = np.zeros((2, n + 1))  # the same plus the coupling term d
        self._drow = np.zeros((1, n + 1))  # d, with a zero in the spare column
        self._drow_head = self._drow[0, :n]
        self._scol = np.zeros((2, 1))  # S[:, 2] as a contiguous column
        self.goal_term = np.zeros(n)  # αz βz g
        self._inputs = DofVectors(n)

    def set_goal(self, goal: FloatArray) -> None:
        """g changed: αz βz g, and its share of the step's input with the next S."""
        np.multiply(goal, self._k, out=self.goal_term)
        self._tau = math.nan  # the goal term of the step is refreshed with S

    def advance(self, tau: float, phase: float, r: float, coupling: ArrayLike | None) -> None:
        """One step of eqs. (1)–(2) of length τ = Ω dt from ``phase``, f held at its value there.

        Args:
            tau: Ω dt.
            phase: φ at the start of the step.
            r: the amplitude of eq. (3).
            coupling: d per DOF (eq. (15)) or ``None``.

        Raises:
            ConfigError: τ beyond the euler integrator's limit, or a coupling of the wrong length
                or not finite (then nothing changes).
        """
        if tau != self._tau:
            self._set_tau(tau)
        # (3)–(4): u' = [Σ Γ w per DOF, Σ Γ] in one product; f = r u'/Σ Γ. The step is
        # [y, z] ← S [y, z, f + αz βz g + d] = Ss [y, z, u'] + S[:, 2] ⊗ (αz βz g + d), with
        # Ss = S whose input column is scaled by r / Σ Γ (two scalar writes).
        u = self._u
        self._wa.dot(self._bank.evaluate(phase), out=u)
        scale = r / u.item(self._n)
        ss, sm = self._Ss, self._S
        ss[0, 2] = sm.item(0, 2) * scale
        ss[1, 2] = sm.item(1, 2) * scale
        ss.dot(self._xa, out=self._xn)
        if coupling is None:
            c = self._c
        else:
            c = self._cd
            self._drow_head[...] = self._inputs.check("coupling", coupling)
            self._scol.dot(self._drow, out=c)  # S[:, 2] ⊗ d
            np.add(c, self._c, out=c)
        np.add(self._xn, c, out=self._xs)  # (1)–(2)

    def _set_tau(self, tau: float) -> None:
        if tau >= self._tau_max:
            raise ConfigError(
                f"omega*dt must be < {self._tau_max:g} for the euler integrator, got {tau:g}"
            )
        sm = step_matrix(self._integrator, tau, self._alpha, self._k, out=self._S)
        self._Ss[:, :2] = sm[:, :2]
        self._scol[:] = sm[:, 2:]
        np.multiply(self._scol, self.goal_term, out=self._c[:, : self._n])
        self._tau = tau
