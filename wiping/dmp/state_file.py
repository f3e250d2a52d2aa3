"""The DMP state file: a :class:`~wiping.dmp.state.DMPState` written and read, in two formats.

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
names the file and what is wrong (the entries' checks: :mod:`wiping.dmp.schema`).
:func:`write_state` applies the same checks before it touches the file, so it never writes a
file that :func:`read_state` would refuse. Files are written with the package's atomic writer
(:mod:`wiping.util.atomic`).
"""

from __future__ import annotations

import io
import json
import math
import os
import stat
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from wiping.dmp.schema import ARRAYS, META, phase_source_entry
from wiping.dmp.state import DMPState
from wiping.errors import ConfigError, StateFileError
from wiping.util.atomic import atomic_write_bytes

MAX_STATE_BYTES = 64 * 2**20
"""Largest state file read or written, and largest total size of an ``.npz``'s entries."""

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


def _encode(state: DMPState, json_format: bool, where: str) -> bytes:
    """The file's bytes, after :meth:`DMPState.check` (the phase source in canonical form)."""
    state.check(where)
    meta = state.meta()
    meta["phase_source"] = phase_source_entry(state.phase_source, where)
    if json_format:
        d = {**meta, **{name: getattr(state, name).tolist() for name in ARRAYS}}
        return json.dumps(d, indent=1, allow_nan=False).encode()
    buf = io.BytesIO()
    arrays = {name: np.ascontiguousarray(getattr(state, name)) for name in ARRAYS}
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
        allowed = {f"{k}.npy" for k in ("meta", *ARRAYS)}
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
    extra = sorted(k for k in meta if k not in META)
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
