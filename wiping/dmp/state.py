"""The complete state of a :class:`~wiping.dmp.primitive.PeriodicDMP`, and its file format.

A state file holds everything needed to continue exactly where a DMP stopped: weights, P,
y, z, goal, amplitude r, the per-DOF modes, the configuration (:class:`DMPParams`) and the
phase source's state (phase, period counter, Ω, and for an adaptive oscillator its Fourier
series). Floats are stored exactly (binary in ``.npz``; shortest round-trip repr in
``.json``), so loading and continuing is bit-identical to never stopping.

Two formats, chosen by the file name: ``*.json`` (text) or anything else (NumPy ``.npz``:
the arrays as float64 ``.npy`` entries plus a JSON ``meta`` entry holding the rest). Both
carry ``schema_version``.

Reading never surprises: a file that is not exactly such a state (another version, a
missing or unknown entry, a value of the wrong type — a bool where a number is meant, a
float where an integer is meant —, NaN or inf, a shape that does not fit the
configuration, an object, complex or integer array, a file or an unpacked archive larger
than :data:`MAX_STATE_BYTES`, JSON nested too deeply, a phase source that cannot be
restored, ...) raises :class:`~wiping.errors.StateFileError` with a one-line message that
names the file and what is wrong. :func:`write_state` applies the same checks before it
touches the file, so it never writes a file that :func:`read_state` would refuse. Files are
written with the package's atomic writer (:mod:`wiping.util.atomic`).
"""

from __future__ import annotations

import copy
import io
import json
import math
import os
import stat
import struct
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np
from numpy.typing import NDArray

from wiping.dmp.learning import MODES
from wiping.dmp.params import DMPParams
from wiping.dmp.phase import AFOParams, phase_source_from_state
from wiping.errors import ConfigError, StateFileError
from wiping.util.atomic import atomic_write_bytes

FloatArray = NDArray[np.float64]

SCHEMA_VERSION = 2
READABLE_VERSIONS: tuple[int, ...] = (1, 2)
"""Version 1 differs only in carrying ``n_dofs`` among the params (now the goal's length)."""
MAX_STATE_BYTES = 64 * 2**20
"""Largest state file read or written, and largest total size of an ``.npz``'s entries."""

_ARRAYS: tuple[str, ...] = ("goal", "y", "z", "weights", "P")
_META: tuple[str, ...] = ("schema_version", "params", "amplitude", "modes", "phase_source")
_ENTRIES: tuple[str, ...] = (*_META, *_ARRAYS)
_PERIOD_LIMIT = 2**62
# the type of every DMPParams field in a file: "int", "number", "number?" (or null), "str"
_PARAM_TYPES: dict[str, str] = {
    "n_kernels": "int",
    "alpha_z": "number",
    "beta_z": "number?",
    "width_factor": "number",
    "r": "number",
    "forgetting": "number",
    "p_init": "number",
    "p_min": "number",
    "p_max": "number?",
    "integrator": "str",
    "learning_error": "str",
}
_AFO_PARAM_TYPES: dict[str, str] = {
    f.name: "int" if f.name == "n_harmonics" else "number" for f in fields(AFOParams)
}
_SOURCE_ENTRIES: dict[str, tuple[str, ...]] = {
    "constant": ("kind", "phase", "period_index", "omega"),
    "afo": ("kind", "phase", "period_index", "omega", "alpha", "beta", "primed", "params"),
}
_SOURCE_OPTIONAL: frozenset[str] = frozenset({"primed"})  # absent in early files: True
# what the container formats (zipfile, zlib, the .npy header parser) raise on corrupt input
_CORRUPT: tuple[type[BaseException], ...] = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    struct.error,
    EOFError,
    OSError,
    ValueError,
    TypeError,
    KeyError,
    IndexError,
    OverflowError,
    NotImplementedError,
    RuntimeError,
    SyntaxError,
)


# ------------------------------------------------------------------------------ checks
def _show(value: object) -> str:
    """A short one-line description of ``value`` for a message."""
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, int):
        return (
            repr(value) if value.bit_length() <= 256 else f"an integer of {value.bit_length()} bits"
        )
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        text = repr(value)
        return text if len(text) <= 40 else text[:36] + "...'"
    if isinstance(value, list | tuple):
        n = len(value)
        return f"a list of {n} item{'' if n == 1 else 's'}"
    if isinstance(value, Mapping):
        return "a mapping"
    return f"a value of type {type(value).__name__}"


def _is_number(value: object) -> TypeGuard[int | float]:
    """A JSON number: int or float (NumPy's float64 is a float), not a bool."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_int(value: object) -> TypeGuard[int]:
    """A JSON integer: int, not a bool."""
    return isinstance(value, int) and not isinstance(value, bool)


def _as_float(value: int | float) -> float:
    """``float(value)``; an integer too large for a float is inf."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _check_type(name: str, value: object, kind: str) -> str | None:
    """The problem with ``value`` for a field of type ``kind`` (see _PARAM_TYPES), if any."""
    if kind == "int":
        ok, what = _is_int(value), "an integer"
    elif kind == "number":
        ok, what = _is_number(value), "a number"
    elif kind == "number?":
        ok, what = value is None or _is_number(value), "a number or null"
    else:
        ok, what = isinstance(value, str), "a string"
    return None if ok else f"{name} must be {what}, got {_show(value)}"


def _entries(
    found: Any, expected: tuple[str, ...], optional: frozenset[str] = frozenset()
) -> str | None:
    """The problem with the keys of a mapping (missing first, then unknown), if any."""
    missing = [k for k in expected if k not in found and k not in optional]
    if missing:
        return f"missing entries {missing}"
    unknown = sorted(str(k) for k in found if k not in expected)
    if unknown:
        return f"unknown entries {unknown}"
    return None


def _check_version(version: object, where: str) -> int:
    """``version`` if it is a readable schema version, else StateFileError."""
    if not _is_int(version):
        raise StateFileError(f"{where}: schema_version must be an integer, got {_show(version)}")
    if version not in READABLE_VERSIONS:
        raise StateFileError(
            f"{where}: schema_version {version} is not supported "
            f"(this version of wiping reads schema_version "
            f"{', '.join(str(v) for v in READABLE_VERSIONS)})"
        )
    return version


def _number_list(name: str, value: object) -> list[float]:
    """A list of JSON numbers as floats, else ConfigError."""
    if not isinstance(value, list | tuple) or not all(_is_number(v) for v in value):
        raise ConfigError(f"{name} is not a list of numbers")
    return [_as_float(v) for v in value]


def _phase_source(raw: object, where: str) -> dict[str, Any]:
    """The phase-source entry checked and restored: its canonical form (``get_state()``)."""
    if not isinstance(raw, Mapping):
        raise StateFileError(f"{where}: phase_source must be a mapping, got {_show(raw)}")
    try:
        return _restore_phase_source(raw)
    except ConfigError as exc:
        raise StateFileError(f"{where}: invalid phase source: {exc}") from None


def _restore_phase_source(raw: Mapping[Any, Any]) -> dict[str, Any]:
    """Type checks the phase sources do not make (bools, strings), then the restore itself."""
    kind = raw.get("kind")
    if not isinstance(kind, str) or kind not in _SOURCE_ENTRIES:
        opts = ", ".join(repr(k) for k in _SOURCE_ENTRIES)
        raise ConfigError(f"kind must be one of {opts}, got {_show(kind)}")
    problem = _entries(raw, _SOURCE_ENTRIES[kind], _SOURCE_OPTIONAL)
    if problem:
        raise ConfigError(problem)
    for name in ("phase", "omega"):
        if not _is_number(raw[name]):
            raise ConfigError(f"{name} must be a number, got {_show(raw[name])}")
    period = raw["period_index"]
    if not _is_int(period):
        raise ConfigError(f"period_index must be an integer, got {_show(period)}")
    if not -_PERIOD_LIMIT <= period <= _PERIOD_LIMIT:
        raise ConfigError(
            f"period_index must be in [{-_PERIOD_LIMIT}, {_PERIOD_LIMIT}], got {_show(period)}"
        )
    state = dict(raw)
    if kind == "afo":
        if "primed" in raw and not isinstance(raw["primed"], bool):
            raise ConfigError(f"primed must be true or false, got {_show(raw['primed'])}")
        params = raw["params"]
        if not isinstance(params, Mapping):
            raise ConfigError(f"params must be a mapping, got {_show(params)}")
        problem = _entries(params, tuple(_AFO_PARAM_TYPES))
        if problem:
            raise ConfigError(f"params: {problem}")
        for name, kind_ in _AFO_PARAM_TYPES.items():
            problem = _check_type(f"params.{name}", params[name], kind_)
            if problem:
                raise ConfigError(problem)
        afo = AFOParams(**params)
        m = afo.n_harmonics + 1
        for name in ("alpha", "beta"):  # before the oscillator allocates its series of m terms
            values = _number_list(name, raw[name])
            if len(values) != m:
                raise ConfigError(f"{name} must have {m} elements, got {len(values)}")
            state[name] = values
        state["params"] = dict(params)
    return phase_source_from_state(state).get_state()


def _params(raw: object, version: int, n_dofs: int | None, where: str) -> DMPParams:
    """The params entry, strictly typed and validated by DMPParams, else StateFileError."""
    if not isinstance(raw, Mapping):
        raise StateFileError(f"{where}: params must be a mapping, got {_show(raw)}")
    data = dict(raw)
    if version == 1 and "n_dofs" in data:  # version 1 stored the goal's length in the params
        n = data.pop("n_dofs")
        if not _is_int(n) or (n_dofs is not None and n != n_dofs):
            raise StateFileError(
                f"{where}: invalid params: n_dofs must be the goal's length ({n_dofs}), "
                f"got {_show(n)}"
            )
    missing = [k for k in _PARAM_TYPES if k not in data]
    if missing:
        raise StateFileError(f"{where}: invalid params: missing entries {missing}")
    for name, kind in _PARAM_TYPES.items():
        problem = _check_type(name, data[name], kind)
        if problem:
            raise StateFileError(f"{where}: invalid params: {problem}")
    try:
        return DMPParams.from_dict(data)
    except (ConfigError, TypeError) as exc:
        raise StateFileError(f"{where}: invalid params: {exc}") from None


def _json_array(name: str, value: object, where: str) -> FloatArray:
    """A JSON number, list of numbers or list of equally long lists of numbers, as float64."""
    ok = _is_number(value)
    if isinstance(value, list):
        if all(_is_number(v) for v in value):
            ok = True
        elif value and all(isinstance(row, list) for row in value):
            width = len(value[0])
            ok = all(len(row) == width and all(_is_number(v) for v in row) for row in value)
    if not ok:
        raise StateFileError(f"{where}: {name} is not an array of numbers")
    try:
        return np.array(value, dtype=np.float64)
    except OverflowError:  # an integer beyond the float range
        raise StateFileError(f"{where}: {name} contains NaN or inf") from None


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
        _check_version(self.schema_version, where)
        p = self.params
        if not isinstance(p, DMPParams):
            raise StateFileError(f"{where}: params must be a DMPParams, got {_show(p)}")
        for name in _ARRAYS:
            arr = getattr(self, name)
            if not isinstance(arr, np.ndarray):
                raise StateFileError(f"{where}: {name} must be a NumPy array, got {_show(arr)}")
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
        if not _is_number(amp):
            raise StateFileError(f"{where}: amplitude must be a number, got {_show(amp)}")
        if not (math.isfinite(amp) and amp > 0.0):
            raise StateFileError(f"{where}: amplitude must be finite and > 0, got {amp!r}")
        if not isinstance(self.modes, tuple | list):
            raise StateFileError(
                f"{where}: modes must be a list of strings, got {_show(self.modes)}"
            )
        if len(self.modes) != self.n_dofs:
            raise StateFileError(
                f"{where}: modes has {len(self.modes)} entries, expected {self.n_dofs}"
            )
        bad = [m for m in self.modes if not isinstance(m, str) or m not in MODES]
        if bad:
            raise StateFileError(f"{where}: unknown mode {_show(bad[0])}")
        lo, hi = float(self.P.min()), float(self.P.max())
        if lo < p.p_min or hi > p.p_ceiling:
            raise StateFileError(
                f"{where}: P must be in [{p.p_min:g}, {p.p_ceiling:g}], "
                f"got values in [{lo:g}, {hi:g}]"
            )
        _phase_source(self.phase_source, where)

    # -------------------------------------------------------------- dict form (JSON)
    def _meta(self) -> dict[str, Any]:
        return {
            "schema_version": self.schema_version,
            # the phase source is stored whole below; params' phase_source and afo only choose
            # the source a DMP builds when it is given none, and are not stored
            "params": {k: v for k, v in self.params.to_dict().items() if k in _PARAM_TYPES},
            "amplitude": float(self.amplitude),
            "modes": list(self.modes),
            "phase_source": copy.deepcopy(self.phase_source),  # not shared with the state
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (arrays as nested lists of floats).

        Returns:
            The entries of a ``.json`` state file.
        """
        d = self._meta()
        for name in _ARRAYS:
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
            _check_version(data["schema_version"], where)
        problem = _entries(data, _ENTRIES)
        if problem:
            raise StateFileError(f"{where}: {problem}")
        version = _check_version(data["schema_version"], where)
        arrays: dict[str, FloatArray] = {}
        for name in _ARRAYS:
            value = data[name]
            arrays[name] = (
                value if isinstance(value, np.ndarray) else _json_array(name, value, where)
            )
        goal = arrays["goal"]
        params = _params(data["params"], version, goal.size if goal.ndim == 1 else None, where)
        amplitude = data["amplitude"]
        if not _is_number(amplitude):
            raise StateFileError(f"{where}: amplitude must be a number, got {_show(amplitude)}")
        modes = data["modes"]
        if not isinstance(modes, list | tuple):
            raise StateFileError(f"{where}: modes must be a list of strings, got {_show(modes)}")
        state = cls(
            params=params,
            goal=arrays["goal"],
            amplitude=_as_float(amplitude),
            y=arrays["y"],
            z=arrays["z"],
            weights=arrays["weights"],
            P=arrays["P"],
            modes=tuple(modes),
            phase_source=_phase_source(data["phase_source"], where),
            schema_version=version,
        )
        state.check(where)
        return state


# ------------------------------------------------------------------------------ files
def _encode(state: DMPState, json_format: bool, where: str) -> bytes:
    """The file's bytes, after :meth:`DMPState.check` (the phase source in canonical form)."""
    state.check(where)
    meta = state._meta()
    meta["phase_source"] = _phase_source(state.phase_source, where)
    if json_format:
        d = {**meta, **{name: getattr(state, name).tolist() for name in _ARRAYS}}
        return json.dumps(d, indent=1, allow_nan=False).encode()
    buf = io.BytesIO()
    arrays = {name: np.ascontiguousarray(getattr(state, name)) for name in _ARRAYS}
    np.savez(buf, meta=np.array(json.dumps(meta, allow_nan=False)), **arrays)  # type: ignore[arg-type]
    return buf.getvalue()


def write_state(state: DMPState, path: str | os.PathLike[str]) -> Path:
    """Write ``state`` to ``path`` (``.json`` → JSON, else ``.npz``), atomically.

    The state is checked (:meth:`DMPState.check`) and encoded in memory first, so a state
    that :func:`read_state` would refuse never reaches the disk and the old file is kept.

    Args:
        state: the snapshot.
        path: the target; its parent directories are created.

    Returns:
        The path written.

    Raises:
        ConfigError: if ``state`` is not a :class:`DMPState`.
        StateFileError: if the state does not pass the checks or the file would be larger
            than :data:`MAX_STATE_BYTES`.
    """
    if not isinstance(state, DMPState):
        raise ConfigError(f"state must be a DMPState, got {type(state).__name__}")
    p = Path(path)
    where = f"DMP state file {p}"
    data = _encode(state, p.suffix.lower() == ".json", where)
    if len(data) > MAX_STATE_BYTES:
        raise StateFileError(
            f"{where}: too large ({len(data)} bytes; the limit is {MAX_STATE_BYTES})"
        )
    atomic_write_bytes(p, data)
    return p


def _read_bytes(p: Path, where: str) -> bytes:
    """The file's content: a regular file of at most MAX_STATE_BYTES (never blocks on a FIFO)."""
    limit = MAX_STATE_BYTES
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise StateFileError(f"{where}: cannot read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise StateFileError(f"{where}: not a regular file")
        if info.st_size > limit:
            raise StateFileError(f"{where}: too large ({info.st_size} bytes; the limit is {limit})")
        with os.fdopen(fd, "rb") as fh:
            fd = -1  # the file object closes it
            data = fh.read(limit + 1)
    except OSError as exc:
        raise StateFileError(f"{where}: cannot read: {exc.strerror or exc}") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > limit:  # grew while being read
        raise StateFileError(f"{where}: too large (more than {limit} bytes)")
    return data


def _parse_json(text: bytes | str, where: str, label: str = "") -> Any:
    """``json.loads`` of UTF-8 text, or StateFileError("<where>: <label>not valid JSON: ...")."""
    try:
        return json.loads(text.decode("utf-8") if isinstance(text, bytes) else text)
    except RecursionError:
        raise StateFileError(f"{where}: {label}not valid JSON: nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError, too many digits
        raise StateFileError(f"{where}: {label}not valid JSON: {exc}") from None


def _npy(raw: bytes, name: str, where: str) -> np.ndarray:
    """One ``.npy`` entry, parsed without unpickling or allocating more than it holds."""
    fp = io.BytesIO(raw)
    try:
        version = np.lib.format.read_magic(fp)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fp)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fp)
        else:
            raise ValueError(f"unsupported .npy version {version[0]}.{version[1]}")
    except (ValueError, TypeError, SyntaxError, RecursionError, OverflowError) as exc:
        raise StateFileError(f"{where}: {name} is not a NumPy array: {exc}") from None
    if dtype.hasobject:
        raise StateFileError(f"{where}: {name} is an object array (not allowed)")
    if any(n < 0 for n in shape):
        raise StateFileError(f"{where}: {name} is not a NumPy array: invalid shape {shape}")
    if dtype.itemsize == 0:
        raise StateFileError(f"{where}: {name} is not a NumPy array: dtype {dtype} has size 0")
    count = math.prod(shape)
    need, have = count * dtype.itemsize, len(raw) - fp.tell()
    if need != have:
        raise StateFileError(
            f"{where}: {name} is not a NumPy array: expected {need} bytes of data, got {have}"
        )
    try:
        flat = np.frombuffer(raw, dtype=dtype, count=count, offset=fp.tell())
    except (ValueError, OverflowError) as exc:
        raise StateFileError(f"{where}: {name} is not a NumPy array: {exc}") from None
    try:
        return flat.reshape(shape, order="F" if fortran else "C")
    except (ValueError, OverflowError):  # dimensions too large (with a zero among them)
        raise StateFileError(
            f"{where}: {name} is not a NumPy array: invalid shape {shape}"
        ) from None


def _unpack_npz(raw: bytes, where: str) -> dict[str, Any]:
    """The entries of an ``.npz`` state: ``meta`` parsed, the arrays as float64."""
    limit = MAX_STATE_BYTES
    try:
        zf = zipfile.ZipFile(io.BytesIO(raw))
    except _CORRUPT as exc:
        raise StateFileError(
            f"{where}: not a DMP state file: not an .npz archive ({exc})"
        ) from None
    with zf:
        infos = zf.infolist()
        names = [info.filename for info in infos]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise StateFileError(f"{where}: duplicate entries {dup}")
        if sum(info.file_size for info in infos) > limit:
            raise StateFileError(f"{where}: too large when unpacked (more than {limit} bytes)")
        allowed = {f"{k}.npy" for k in ("meta", *_ARRAYS)}
        unknown = sorted(n for n in names if n not in allowed)
        if unknown:
            raise StateFileError(f"{where}: unknown entries {unknown}")
        if "meta.npy" not in names:
            raise StateFileError(f"{where}: missing entries ['meta']")
        entries: dict[str, np.ndarray] = {}
        for info in infos:
            try:
                data = zf.read(info)
            except _CORRUPT as exc:
                raise StateFileError(f"{where}: not a DMP state file: {exc}") from None
            entries[info.filename[:-4]] = _npy(data, info.filename[:-4], where)
    meta_arr = entries.pop("meta")
    if meta_arr.dtype.kind != "U" or meta_arr.shape != ():
        raise StateFileError(
            f"{where}: meta is not a JSON string (dtype {meta_arr.dtype}, shape {meta_arr.shape})"
        )
    meta = _parse_json(str(meta_arr.item()), where, "meta is ")
    if not isinstance(meta, dict):
        raise StateFileError(f"{where}: not a DMP state (expected a mapping)")
    extra = sorted(k for k in meta if k not in _META)
    if extra:
        raise StateFileError(f"{where}: meta has unknown entries {extra}")
    for name, arr in entries.items():
        if arr.dtype.kind != "f" or arr.dtype.itemsize != 8:
            raise StateFileError(f"{where}: {name} has dtype {arr.dtype}, expected float64")
        meta[name] = np.array(arr, dtype=np.float64, order="C")  # a copy in native order
    return meta


def read_state(path: str | os.PathLike[str]) -> DMPState:
    """Read a file written by :func:`write_state`.

    Args:
        path: a ``.json`` file, or an ``.npz`` archive (any other name).

    Returns:
        The state, checked (:meth:`DMPState.check`).

    Raises:
        StateFileError: on any problem: ``"DMP state file <path>: <what is wrong>"``.
    """
    p = Path(path)
    where = f"DMP state file {p}"
    raw = _read_bytes(p, where)
    data = _parse_json(raw, where) if p.suffix.lower() == ".json" else _unpack_npz(raw, where)
    return DMPState.from_dict(data, where)
