"""The complete state of a :class:`~wiping.dmp.primitive.PeriodicDMP`: :class:`DMPState`.

A snapshot holds everything needed to continue exactly where a DMP stopped: weights, P, y, z,
goal, amplitude r, the per-DOF modes, the configuration (:class:`DMPParams`) and the phase
source's state (phase, period counter, Ω, and for an adaptive oscillator its Fourier series).
:meth:`DMPState.check` is what makes a snapshot one a DMP can continue from exactly (the checks
:func:`~wiping.dmp.state_file.read_state` and :func:`~wiping.dmp.state_file.write_state` apply);
:meth:`DMPState.to_dict` and :meth:`DMPState.from_dict` are its dict form, whose entries are
those of :mod:`wiping.dmp.schema`; the files are :mod:`wiping.dmp.state_file`'s.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wiping.dmp.learning import MODES
from wiping.dmp.params import DMPParams
from wiping.dmp.schema import (
    ARRAYS,
    ENTRIES,
    PARAM_TYPES,
    SCHEMA_VERSION,
    as_float,
    check_version,
    entries_problem,
    is_number,
    json_array,
    params_entry,
    phase_source_entry,
    show,
)
from wiping.errors import StateFileError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DMPState:
    """Snapshot of a DMP (arrays are copies, owned by the snapshot).

    Attributes:
        params: the configuration.
        goal: g, shape (n_dofs,).
        amplitude: r of eq. (3), > 0.
        y: position per DOF.
        z: scaled velocity per DOF.
        weights: w, shape (n_dofs, N).
        P: RLS covariance, shape (n_dofs, N), within [p_min, p_max].
        modes: "learn", "adapt" or "repeat" per DOF.
        phase_source: :meth:`~wiping.dmp.phase.PhaseSource.get_state` of the phase source.
        schema_version: the file format's version.
    """

    params: DMPParams
    goal: FloatArray
    amplitude: float
    y: FloatArray
    z: FloatArray
    weights: FloatArray
    P: FloatArray
    modes: tuple[str, ...]
    phase_source: dict[str, Any]
    schema_version: int = SCHEMA_VERSION

    @property
    def n_dofs(self) -> int:
        """Number of DOFs: the length of :attr:`goal`."""
        return int(self.goal.size)

    def expected_shapes(self) -> dict[str, tuple[int, ...]]:
        """The array shapes that the goal's length and :attr:`params` imply.

        Returns:
            Shape per array name.
        """
        n, k = self.n_dofs, self.params.n_kernels
        return {"goal": (n,), "y": (n,), "z": (n,), "weights": (n, k), "P": (n, k)}

    def check(self, where: str = "DMP state") -> None:
        """Check every field: types, shapes, values, modes, the phase source.

        These are the checks :func:`read_state` and :func:`write_state` apply.

        Args:
            where: the prefix of the message (e.g. ``"DMP state file <path>"``).

        Raises:
            StateFileError: ``"<where>: <what is wrong>"``, one line.
        """
        check_version(self.schema_version, where)
        p = self.params
        if not isinstance(p, DMPParams):
            raise StateFileError(f"{where}: params must be a DMPParams, got {show(p)}")
        for name in ARRAYS:
            arr = getattr(self, name)
            if not isinstance(arr, np.ndarray):
                raise StateFileError(f"{where}: {name} must be a NumPy array, got {show(arr)}")
            if arr.dtype != np.float64:
                raise StateFileError(f"{where}: {name} has dtype {arr.dtype}, expected float64")
        if self.goal.ndim != 1 or self.n_dofs < 1:
            raise StateFileError(f"{where}: goal must be a vector, got shape {self.goal.shape}")
        for name, shape in self.expected_shapes().items():
            arr = getattr(self, name)
            if arr.shape != shape:
                raise StateFileError(
                    f"{where}: {name} has shape {arr.shape}, expected {shape} "
                    f"for n_dofs={self.n_dofs}, n_kernels={p.n_kernels}"
                )
            if not np.all(np.isfinite(arr)):
                raise StateFileError(f"{where}: {name} contains NaN or inf")
        amp = self.amplitude
        if not is_number(amp):
            raise StateFileError(f"{where}: amplitude must be a number, got {show(amp)}")
        if not (math.isfinite(amp) and amp > 0.0):
            raise StateFileError(f"{where}: amplitude must be finite and > 0, got {amp!r}")
        if not isinstance(self.modes, tuple | list):
            raise StateFileError(
                f"{where}: modes must be a list of strings, got {show(self.modes)}"
            )
        if len(self.modes) != self.n_dofs:
            raise StateFileError(
                f"{where}: modes has {len(self.modes)} entries, expected {self.n_dofs}"
            )
        bad = [m for m in self.modes if not isinstance(m, str) or m not in MODES]
        if bad:
            raise StateFileError(f"{where}: unknown mode {show(bad[0])}")
        lo, hi = float(self.P.min()), float(self.P.max())
        if lo < p.p_min or hi > p.p_ceiling:
            raise StateFileError(
                f"{where}: P must be in [{p.p_min:g}, {p.p_ceiling:g}], "
                f"got values in [{lo:g}, {hi:g}]"
            )
        phase_source_entry(self.phase_source, where)

    # -------------------------------------------------------------- dict form (JSON)
    def meta(self) -> dict[str, Any]:
        """The entries besides the arrays (JSON-ready; an ``.npz`` file's ``meta`` entry).

        Returns:
            schema_version, params (those a file stores), amplitude, modes and phase_source.
        """
        return {
            "schema_version": self.schema_version,
            # the phase source is stored whole below; params' phase_source and afo only choose
            # the source a DMP builds when it is given none, and are not stored
            "params": {k: v for k, v in self.params.to_dict().items() if k in PARAM_TYPES},
            "amplitude": float(self.amplitude),
            "modes": list(self.modes),
            "phase_source": copy.deepcopy(self.phase_source),  # not shared with the state
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (arrays as nested lists of floats).

        Returns:
            The entries of a ``.json`` state file.
        """
        d = self.meta()
        for name in ARRAYS:
            d[name] = np.asarray(getattr(self, name)).tolist()
        return d

    @classmethod
    def from_dict(cls, data: object, where: str = "DMP state") -> DMPState:
        """Inverse of :meth:`to_dict`, checked.

        The arrays may be nested lists (JSON) or float64 arrays (``.npz``).

        Args:
            data: the entries.
            where: the prefix of error messages.

        Returns:
            The state (its phase source in canonical form).

        Raises:
            StateFileError: on any problem, one line.
        """
        if not isinstance(data, Mapping):
            raise StateFileError(f"{where}: not a DMP state (expected a mapping)")
        if "schema_version" in data:  # first: another version may have other entries
            check_version(data["schema_version"], where)
        problem = entries_problem(data, ENTRIES)
        if problem:
            raise StateFileError(f"{where}: {problem}")
        version = check_version(data["schema_version"], where)
        arrays: dict[str, FloatArray] = {}
        for name in ARRAYS:
            value = data[name]
            arrays[name] = (
                value if isinstance(value, np.ndarray) else json_array(name, value, where)
            )
        goal = arrays["goal"]
        params = params_entry(data["params"], version, goal.size if goal.ndim == 1 else None, where)
        amplitude = data["amplitude"]
        if not is_number(amplitude):
            raise StateFileError(f"{where}: amplitude must be a number, got {show(amplitude)}")
        modes = data["modes"]
        if not isinstance(modes, list | tuple):
            raise StateFileError(f"{where}: modes must be a list of strings, got {show(modes)}")
        state = cls(
            params=params,
            goal=arrays["goal"],
            amplitude=as_float(amplitude),
            y=arrays["y"],
            z=arrays["z"],
            weights=arrays["weights"],
            P=arrays["P"],
            modes=tuple(modes),
            phase_source=phase_source_entry(data["phase_source"], where),
            schema_version=version,
        )
        state.check(where)
        return state
