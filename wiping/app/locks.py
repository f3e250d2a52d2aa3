"""The lock of an output folder: one run at a time writes it.

The lock of the folder ``<parent>/<name>`` is the file ``<parent>/.<name>.lock`` held with an
exclusive ``flock`` (:func:`lock_folder`), which the kernel releases when the process dies; it
holds the holder's pid, for the message that refuses a second run. :func:`unlock_folder` removes
the file while still holding it, so that the next run locks a new file. A forked child (a sweep's
worker) drops the locks it inherited at once: it must not keep a folder locked after its parent
is gone. Without ``fcntl`` (not POSIX) there is no lock.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from wiping.app.folders import os_reason, path_error

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock
    fcntl = None  # type: ignore[assignment]

_HELD: set[int] = set()
"""The lock descriptors this process holds."""


def lock_folder(path: Path, label: str, given: Path) -> int | None:
    """Take the lock file ``path`` (``flock``), or refuse: another run is writing the folder.

    Args:
        path: the lock file (created if missing).
        label: how messages name the folder (the command's option).
        given: the folder as the user named it.

    Returns:
        The lock's descriptor (``None`` without ``fcntl``), for :func:`unlock_folder`.

    Raises:
        WipingError: one line naming ``label`` and ``given``: the lock is held by another run
            (its pid), or cannot be created or taken.
    """
    if fcntl is None:  # pragma: no cover
        return None
    for _ in range(10):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise path_error(label, given, f"cannot create {path}: {os_reason(exc)}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise path_error(
                label,
                given,
                f"in use by another wiping run (pid {pid}); wait for it to "
                "finish or choose another folder",
            ) from None
        try:  # the holder before us may have removed the file: lock the one on disk
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            _HELD.add(fd)
            return fd
        os.close(fd)
    raise path_error(label, given, f"cannot take the lock {path}")


def unlock_folder(fd: int | None, path: Path) -> None:
    """Release the lock :func:`lock_folder` took (``fd``) and remove its file ``path``."""
    if fd is None:
        return
    with contextlib.suppress(OSError):
        path.unlink()  # while still holding it: the next run locks a new file
    _HELD.discard(fd)
    os.close(fd)


def _drop_locks_in_child() -> None:
    """A forked child (a sweep worker) must not keep a folder locked after its parent is gone."""
    for fd in _HELD:
        with contextlib.suppress(OSError):
            os.close(fd)
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_drop_locks_in_child)

__all__ = ["lock_folder", "unlock_folder"]
