"""Periodic dynamic movement primitives with incremental learning, eqs. (1)–(9).

The equations as implemented are in ``docs/method.md``.

- :class:`DMPParams` — configuration (αz, βz, N, hi, r, λ, P bounds, integrator).
- :class:`PeriodicDMP` — n DOFs sharing one phase; :meth:`~PeriodicDMP.step`,
  :meth:`~PeriodicDMP.learn_from_reference` (eqs. 6–9), :meth:`~PeriodicDMP.update_from_error`
  (eqs. 7–8 with an external error: eqs. 14, 16, 17), per-DOF modes, batch fit, save/load.
  Its parts: the transformation system (:mod:`~wiping.dmp.transformation`, eqs. 1–4, with the
  step matrices of :mod:`~wiping.dmp.integrators` and the kernels of :mod:`~wiping.dmp.kernels`),
  the online learning by mode (:mod:`~wiping.dmp.learning`, on the kernel RLS of
  :mod:`~wiping.dmp.rls`), the batch fit (:mod:`~wiping.dmp.batch`).
- Phase sources: :class:`ConstantPhase` (eq. 5) and :class:`AdaptiveFrequencyOscillator`.
- :class:`DMPState` (:mod:`~wiping.dmp.state`), its entries (:mod:`~wiping.dmp.schema`,
  :data:`SCHEMA_VERSION`) and its files (:mod:`~wiping.dmp.state_file`).
"""

from wiping.dmp.batch import BatchFit, batch_ls, batch_lwr, batch_rls, forcing_target
from wiping.dmp.derivatives import periodic_derivatives
from wiping.dmp.kernels import KernelBank, activations, kernel_centres
from wiping.dmp.learning import MODES
from wiping.dmp.params import DMPParams, euler_step_limit
from wiping.dmp.phase import (
    AdaptiveFrequencyOscillator,
    AFOParams,
    ConstantPhase,
    PhaseSource,
    phase_source_from_state,
)
from wiping.dmp.primitive import PeriodicDMP
from wiping.dmp.schema import SCHEMA_VERSION
from wiping.dmp.state import DMPState
from wiping.dmp.state_file import read_state, write_state

__all__ = [
    "MODES",
    "SCHEMA_VERSION",
    "AFOParams",
    "AdaptiveFrequencyOscillator",
    "BatchFit",
    "ConstantPhase",
    "DMPParams",
    "DMPState",
    "KernelBank",
    "PeriodicDMP",
    "PhaseSource",
    "activations",
    "batch_ls",
    "batch_lwr",
    "batch_rls",
    "euler_step_limit",
    "forcing_target",
    "kernel_centres",
    "periodic_derivatives",
    "phase_source_from_state",
    "read_state",
    "write_state",
]
