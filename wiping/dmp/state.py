"""The complete state of a :class:`~wiping.dmp.primitive.PeriodicDMP`, and its file format.

A state file holds everything needed to continue exactly where a DMP stopped: weights, P,
y, z, goal, amplitude r, the per-DOF modes, the configuration (:class:`DMPParams`) and the
phase source's state (phase, period counter, Ω, and for an adaptive oscillator its Fourier
series). Floats are stored exactly (binary in ``.npz``; shortest round-trip repr in
``.json``), so loading and continuing is bit-identical to never stopping.

Two formats, chosen by the file name: ``*.json`` (text) or anything else (NumPy ``.npz``:
the arrays plus a JSON ``meta`` entry). Both carry ``schema_version``; a file of another
version, with missing entries, or with shapes that do not fit its configuration raises
:class:`~wiping.errors.StateFileError`.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wiping.dmp.params import DMPParams
from wiping.errors import ConfigError, StateFileError

FloatArray = NDArray[np.float64]

SCHEMA_VERSION = 2
READABLE_VERSIONS: tuple[int, ...] = (1, 2)
"""Version 1 differs only in carrying ``n_dofs`` among the params (now the goal's length)."""
MODES: tuple[str, ...] = ("learn", "adapt", "repeat")
_ARRAYS: tuple[str, ...] = ("goal", "y", "z", "weights", "P")


@dataclass(frozen=True)
class DMPState:
    """Snapshot of a DMP (arrays are copies, owned by the snapshot)."""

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
        """The array shapes that the goal's length and :attr:`params` imply."""
        n, k = self.n_dofs, self.params.n_kernels
        return {"goal": (n,), "y": (n,), "z": (n,), "weights": (n, k), "P": (n, k)}

    def check(self, where: str = "DMP state") -> None:
        """Raise :class:`StateFileError` unless shapes, values and modes fit the params."""
        p = self.params
        for name, shape in self.expected_shapes().items():
            arr = getattr(self, name)
            if arr.shape != shape:
                raise StateFileError(
                    f"{where}: {name} has shape {arr.shape}, expected {shape} "
                    f"for n_dofs={self.n_dofs}, n_kernels={p.n_kernels}"
                )
            if not np.all(np.isfinite(arr)):
                raise StateFileError(f"{where}: {name} contains NaN or inf")
        if self.goal.ndim != 1 or self.n_dofs < 1:
            raise StateFileError(f"{where}: goal must be a vector, got shape {self.goal.shape}")
        if len(self.modes) != self.n_dofs:
            raise StateFileError(
                f"{where}: modes has {len(self.modes)} entries, expected {self.n_dofs}"
            )
        bad = [m for m in self.modes if m not in MODES]
        if bad:
            raise StateFileError(f"{where}: unknown mode {bad[0]!r}")
        cov = self.P
        if float(cov.min()) < p.p_min or float(cov.max()) > p.p_ceiling:
            raise StateFileError(f"{where}: P outside [p_min, p_max]")
        if not (np.isfinite(self.amplitude) and self.amplitude > 0.0):
            raise StateFileError(f"{where}: amplitude must be > 0, got {self.amplitude!r}")

    # -------------------------------------------------------------- dict form (JSON)
    def _meta(self) -> dict[str, Any]:
        return {
            "schema_version": self.schema_version,
            "params": self.params.to_dict(),
            "amplitude": float(self.amplitude),
            "modes": list(self.modes),
            "phase_source": self.phase_source,
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (arrays as nested lists of floats)."""
        d = self._meta()
        for name in _ARRAYS:
            d[name] = np.asarray(getattr(self, name)).tolist()
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "DMP state") -> DMPState:
        """Inverse of :meth:`to_dict`, checked (:class:`StateFileError` on any problem)."""
        if not isinstance(data, dict):
            raise StateFileError(f"{where}: not a DMP state (expected a mapping)")
        version = data.get("schema_version")
        if version not in READABLE_VERSIONS:
            raise StateFileError(
                f"{where}: schema_version {version!r} is not supported "
                f"(this version of wiping reads schema_version "
                f"{', '.join(str(v) for v in READABLE_VERSIONS)})"
            )
        missing = [
            k for k in ("params", "amplitude", "modes", "phase_source", *_ARRAYS) if k not in data
        ]
        if missing:
            raise StateFileError(f"{where}: missing entries {missing}")
        try:
            raw_params = dict(data["params"])
            if version == 1:  # version 1 stored n_dofs in the params; it is the goal's length now
                raw_params.pop("n_dofs", None)
            params = DMPParams.from_dict(raw_params)
        except (ConfigError, TypeError) as exc:
            raise StateFileError(f"{where}: invalid params: {exc}") from None
        arrays: dict[str, FloatArray] = {}
        for name in _ARRAYS:
            try:
                arrays[name] = np.array(data[name], dtype=float)
            except (TypeError, ValueError):
                raise StateFileError(f"{where}: {name} is not an array of numbers") from None
        phase_source = data["phase_source"]
        if not isinstance(phase_source, dict):
            raise StateFileError(f"{where}: phase_source is not a mapping")
        state = cls(
            params=params,
            goal=arrays["goal"],
            amplitude=float(data["amplitude"]),
            y=arrays["y"],
            z=arrays["z"],
            weights=arrays["weights"],
            P=arrays["P"],
            modes=tuple(str(m) for m in data["modes"]),
            phase_source=dict(phase_source),
        )
        state.check(where)
        return state


# ------------------------------------------------------------------------------ files
def _atomic_write(path: Path, write: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_state(state: DMPState, path: str | os.PathLike[str]) -> Path:
    """Write ``state`` to ``path`` (``.json`` → JSON, else ``.npz``), atomically."""
    p = Path(path)
    if p.suffix.lower() == ".json":
        text = json.dumps(state.to_dict(), indent=1).encode()
        _atomic_write(p, lambda fh: fh.write(text))
    else:
        meta = json.dumps(state._meta())
        arrays = {name: np.asarray(getattr(state, name)) for name in _ARRAYS}
        _atomic_write(p, lambda fh: np.savez(fh, meta=np.array(meta), **arrays))  # type: ignore[arg-type]
    return p


def read_state(path: str | os.PathLike[str]) -> DMPState:
    """Read a file written by :func:`write_state` (:class:`StateFileError` on any problem)."""
    p = Path(path)
    where = f"DMP state file {p}"
    if p.suffix.lower() == ".json":
        try:
            data = json.loads(p.read_text())
        except OSError as exc:
            raise StateFileError(f"{where}: cannot read: {exc.strerror}") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise StateFileError(f"{where}: not valid JSON: {exc}") from None
        return DMPState.from_dict(data, where)
    try:
        with np.load(p, allow_pickle=False) as npz:
            files = set(npz.files)
            if "meta" not in files:
                raise StateFileError(f"{where}: missing entries ['meta']")
            data = json.loads(str(npz["meta"]))
            if isinstance(data, dict):
                for name in _ARRAYS:
                    if name in files:
                        data[name] = npz[name]
    except OSError as exc:
        raise StateFileError(f"{where}: cannot read: {exc.strerror or exc}") from None
    except (zipfile.BadZipFile, ValueError, json.JSONDecodeError) as exc:
        raise StateFileError(f"{where}: not a DMP state file: {exc}") from None
    return DMPState.from_dict(data, where)
