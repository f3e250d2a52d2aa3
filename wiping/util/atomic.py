"""Atomic output files: a reader sees either the old file or the complete new one, never a part.

Every writer goes through :func:`atomic_path`: the data goes to a hidden temporary file in the
target's directory (same file system, so the rename is atomic), is flushed to disk with
``fsync``, and is moved over the target with :func:`os.replace`. On any exception, including
:class:`KeyboardInterrupt`, the temporary file is removed and the old target is left untouched.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import secrets
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

PathLike = str | os.PathLike[str]


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(directory: Path) -> None:
    """Persist the rename itself (best effort: not every platform can open a directory)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _create_temp(target: Path) -> Path:
    """Create an empty, unique temp file next to ``target``, keeping its extension.

    The extension stays last (``.name.<hex>.tmp.png``) so writers that pick the format from the
    file name (matplotlib, video encoders) behave as for ``target``. Mode 0o666 minus the umask,
    as for a normally created file.
    """
    for _ in range(100):
        tmp = target.with_name(f".{target.stem}.{secrets.token_hex(4)}.tmp{target.suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"cannot create a temporary file next to {target}")


@contextlib.contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path to write to; on success it is renamed to ``path``.

    The parent directory is created if needed. If the body raises (anything, including
    ``KeyboardInterrupt``) the temporary file is deleted and ``path`` keeps its old content.

    >>> with atomic_path("out/fig.png") as tmp:   # doctest: +SKIP
    ...     fig.savefig(tmp)
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _create_temp(target)
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _fsync_dir(target.parent)


def atomic_write_bytes(path: PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


def atomic_write_text(path: PathLike, text: str, *, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (no newline translation)."""
    atomic_write_bytes(path, text.encode(encoding))


def atomic_save_npz(path: PathLike, /, **arrays: ArrayLike) -> None:
    """Save ``arrays`` as an uncompressed ``.npz`` at exactly ``path`` (no suffix is appended)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)  # type: ignore[arg-type]


def to_json_value(obj: Any) -> Any:
    """``obj`` as plain JSON values: non-finite floats → ``None``, numpy → Python, tuples → lists.

    Dataclasses become dicts of their fields; mapping keys become strings.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return to_json_value(obj.tolist())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_json_value(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): to_json_value(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json_value(v) for v in obj]
    raise TypeError(f"dump_json: cannot encode {type(obj).__name__} as JSON")


def dumps_json(obj: Any) -> str:
    """Deterministic JSON text: sorted keys, 2-space indent, floats by ``repr``, NaN/inf → null."""
    return json.dumps(to_json_value(obj), sort_keys=True, indent=2, allow_nan=False) + "\n"


def dump_json(path: PathLike, obj: Any) -> None:
    """Write ``obj`` as deterministic JSON (:func:`dumps_json`) to ``path`` atomically.

    The text is built in memory before the file is touched, so a failure while encoding (or an
    interrupt at any point) leaves the previous file as it was.
    """
    atomic_write_text(path, dumps_json(obj))
