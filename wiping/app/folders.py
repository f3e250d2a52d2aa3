"""The checks of output folders and files, made before anything runs.

Each fails with one line naming the command's option and the path (a
:class:`~wiping.errors.WipingError`): :func:`check_folder` (the folder can be created or written),
:func:`check_replaceable` (it holds nothing but wiping outputs, so that replacing it as a whole,
:class:`~wiping.app.outputs.OutputSet`, deletes nothing else) and :func:`check_new_file` (a file
such as a ``--video`` can be written: a file is created and removed in its folder).
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path

from wiping.app.manifest import MANIFEST, read_manifest, set_files
from wiping.errors import WipingError

OUTPUT_SUFFIXES = frozenset({".json", ".npz", ".png", ".rrd", ".mp4", ".part"})
"""Files named like these count as outputs in a folder without a manifest (an older set)."""


def path_error(label: str, target: Path, what: str) -> WipingError:
    """The one-line error ``<label> <target>: <what>``."""
    return WipingError(f"{label} {target}: {what}")


def os_reason(exc: OSError) -> str:
    """What went wrong in ``exc``, without the file name."""
    return exc.strerror or str(exc)


def _writable_dir(path: Path) -> bool:
    return os.access(path, os.W_OK | os.X_OK)


def foreign_entry(target: Path) -> str | None:
    """A file in ``target`` that is neither in its set's manifest nor named like an output."""
    manifest = read_manifest(target)
    listed = set(manifest["files"]) if manifest is not None else set()
    for name in set_files(target):
        if name in listed or name == MANIFEST:
            continue
        leaf = name.rsplit("/", 1)[-1]
        if manifest is None and "/" not in name and Path(leaf).suffix in OUTPUT_SUFFIXES:
            continue
        return name
    for d, dirs, _ in os.walk(target):  # symbolic links and other non-files
        for n in dirs:
            if Path(d, n).is_symlink():
                return Path(d, n).relative_to(target).as_posix()
    return None


def check_replaceable(target: Path, label: str, given: Path) -> None:
    """Check that the folder ``target``, if it exists, holds only wiping outputs.

    Raises:
        WipingError: one line naming ``label`` and ``given`` (the folder as the user named it)
            and the first other file.
    """
    if not target.is_dir():
        return
    foreign = foreign_entry(target)
    if foreign is not None:
        raise path_error(
            label,
            given,
            f"holds {foreign!r}, which is not a wiping output; choose a new or empty "
            "folder (the whole folder is replaced by the new outputs)",
        )


def check_folder(target: str | os.PathLike[str], label: str = "--out") -> Path:
    """Check, before anything runs, that ``target`` can be an output folder: its parent is (or
    can be created as) a writable folder, and it is absent or a writable folder.

    Args:
        target: the folder (it and its parents may not exist yet; the parents are created).
        label: how messages name it (the command's option).

    Returns:
        The resolved folder.

    Raises:
        WipingError: one line naming ``label`` and the folder.
    """
    given = Path(target)
    if str(target) == "":
        raise WipingError(f"{label} must name a folder, got ''")
    t = given.resolve()
    if t.name in ("", ".", ".."):
        raise WipingError(f"{label} {given}: cannot be an output folder")
    parent = t.parent
    above = parent
    while not (above.exists() or above.is_symlink()):
        above = above.parent
    if not above.is_dir():
        raise path_error(label, given, f"{above} is not a folder")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise path_error(
            label, given, f"cannot create {exc.filename or parent}: {os_reason(exc)}"
        ) from None
    if t.exists() or t.is_symlink():
        if not t.is_dir():
            raise path_error(label, given, "exists and is not a folder")
        if not _writable_dir(t):
            raise path_error(label, given, "not writable (permission denied)")
    if not _writable_dir(parent):
        raise path_error(label, given, f"permission denied in {parent}")
    return t


def check_new_file(path: Path, label: str = "--video") -> Path:
    """Check, before a run, that a file can be written at ``path``.

    The file's folder (or the nearest existing one above it) must be a writable folder, each name
    on the way must fit the file system's limit, and ``path`` must not be a folder.

    Args:
        path: the file to be written (its folders may not exist yet).
        label: how messages name it (the command's option).

    Returns:
        ``path`` as an absolute path.

    Raises:
        WipingError: one line naming ``label`` and ``path``.
    """
    p = Path(os.path.abspath(path))
    above = p
    while True:  # the nearest existing path at or above p
        try:
            os.stat(above)
            break
        except (FileNotFoundError, NotADirectoryError):
            pass
        except OSError as exc:
            if exc.errno != errno.ENAMETOOLONG:
                raise WipingError(f"{label} {path}: {os_reason(exc)}") from None
        above = above.parent
    if above == p:
        if p.is_dir():
            raise WipingError(f"{label} {path}: is a folder, not a file")
        above = p.parent
    if not above.is_dir():
        raise WipingError(f"{label} {path}: {above} is not a folder")
    try:
        limit = os.pathconf(above, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    for part in p.relative_to(above).parts:
        size = len(os.fsencode(part))
        if size > limit:
            raise WipingError(
                f"{label} {path}: file name too long ({size} bytes; at most {limit} here)"
            )
    if not _writable_dir(above):
        raise WipingError(f"{label} {path}: permission denied in {above}")
    problem = _write_problem(above)
    if problem is not None:
        raise WipingError(f"{label} {path}: cannot write in {above}: {problem}")
    return p


def _write_problem(folder: Path) -> str | None:
    """Why a file cannot be created in ``folder`` (tried: permissions alone do not tell, e.g. in
    ``/proc`` or on a read-only mount, or as root), else ``None``; the trial file is removed."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".wiping-probe-", suffix=".tmp")
    except OSError as exc:
        return os_reason(exc)
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return None


__all__ = [
    "OUTPUT_SUFFIXES",
    "check_folder",
    "check_new_file",
    "check_replaceable",
    "foreign_entry",
    "os_reason",
    "path_error",
]
