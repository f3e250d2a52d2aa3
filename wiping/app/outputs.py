"""Output folders as one consistent set: after any interruption or race a folder holds either the
complete old set of files or the complete new one, never a mix.

How a set is written (:class:`OutputSet`):

1. :meth:`OutputSet.open` checks the folder before anything runs (one-line
   :class:`~wiping.errors.WipingError` otherwise, :mod:`wiping.app.folders`): it is a folder or
   does not exist yet, it and its parent are writable, and it holds nothing but wiping outputs
   (files of an earlier set, or files named like outputs), so that replacing it cannot delete
   anything else. It takes the folder's lock, ``<parent>/.<name>.lock`` (an exclusive ``flock``,
   released by the kernel when the process dies, :mod:`wiping.app.locks`): a second run into the
   same folder is refused at once. It removes what an earlier, killed run left (staging folders
   ``<parent>/.<name>.wiping-<hex>``) and creates a new staging folder.
2. The run writes every file of the set into the staging folder (:meth:`OutputSet.place` gives
   the path for a file of the set; a file outside the folder, such as a ``--video`` elsewhere, is
   staged next to it, in ``<parent>/.<name>.wiping-<hex>.external``).
3. :meth:`OutputSet.commit` flushes every file to disk, writes the manifest :data:`MANIFEST` last
   (each file's size and SHA-256, and a run id; :mod:`wiping.app.manifest`), and swaps the
   staging folder and the target in one ``renameat2(RENAME_EXCHANGE)`` (Linux); the old set is
   then deleted. Files outside the folder are moved into place right after, each atomically.

A process killed (SIGKILL) before the swap leaves the old set in place and a staging folder that
the next run into that folder removes; killed after it, the new set is in place. Ctrl-C removes the
staging folder at once. Where the exchange is not available (not Linux, or a file system without
it) the old folder is renamed aside and the new one renamed in its place; killed between those two
renames the folder is missing until the next run into it puts the old set back.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
import secrets
import shutil
import weakref
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from wiping.app.folders import (
    OUTPUT_SUFFIXES,
    check_folder,
    check_new_file,
    check_replaceable,
    os_reason,
)
from wiping.app.locks import lock_folder, unlock_folder
from wiping.app.manifest import (
    MANIFEST,
    file_entry,
    read_manifest,
    set_files,
    verify,
    write_manifest,
)
from wiping.errors import WipingError
from wiping.util.atomic import atomic_path


def _staging_re(name: str) -> re.Pattern[str]:
    """Names of what a run writes next to the folder ``name``: its staging folder, the folder of
    its files that go elsewhere (``.external``), and the old set renamed aside (``.old``)."""
    return re.compile(rf"\.{re.escape(name)}\.wiping-[0-9a-f]{{8}}(\.old|\.external)?")


# ------------------------------------------------------------------------------- swapping


def _exchange(a: Path, b: Path) -> bool:
    """Swap the paths ``a`` and ``b`` atomically; ``False`` where the system cannot."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(a), None, str(b))


def _fsync(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# ------------------------------------------------------------------------------ the set


class OutputSet:
    """One output folder, replaced as a whole by :meth:`commit` (see the module docstring).

    Use :meth:`open`, ideally as a context manager: leaving the ``with`` block without
    :meth:`commit` (an exception, Ctrl-C) removes the staging folder and keeps the old set::

        with OutputSet.open(Path("out/run")) as outputs:
            write_metrics(outputs.place(outputs.target / "metrics.json"))
            outputs.commit()
    """

    def __init__(self, target: Path, staging: Path, lock_fd: int | None, lock_path: Path) -> None:
        self.target = target
        """The folder the set goes to (absolute, symbolic links resolved)."""
        self.staging = staging
        """The hidden folder the set is written into before :meth:`commit`."""
        self.run_id = staging.name.rsplit("-", 1)[-1]
        self._lock_path = lock_path
        self._external_dir = staging.with_name(f"{staging.name}.external")
        self._external: list[tuple[Path, Path]] = []
        self.committed = False
        # Not closed explicitly (an exception, Ctrl-C): when it is dropped, or at exit at the
        # latest, the staging folders go and the lock is released.
        self._finalizer = weakref.finalize(
            self, _release, staging, self._external_dir, lock_fd, lock_path
        )
        _OPEN.add(self)

    # -- opening ------------------------------------------------------------------------

    @classmethod
    def open(cls, target: str | os.PathLike[str], *, label: str = "--out") -> OutputSet:
        """Check ``target``, take its lock, clean what a killed run left, create the staging
        folder (module docstring, step 1).

        Args:
            target: the output folder (it and its parents may not exist yet).
            label: how messages name it (the command's option).

        Returns:
            The open set; :meth:`commit` makes it the folder, :meth:`close` releases it.

        Raises:
            WipingError: one line naming ``label`` and the folder: it is not a folder, not
                writable, in use by another run, or holds files other than outputs.
        """
        given = Path(target)
        t = check_folder(target, label)
        parent = t.parent
        lock_path = parent / f".{t.name}.lock"
        lock_fd = lock_folder(lock_path, label, given)
        try:
            cls._clean(t)
            check_replaceable(t, label, given)
            staging = parent / f".{t.name}.wiping-{secrets.token_hex(4)}"
            staging.mkdir()
        except BaseException:
            unlock_folder(lock_fd, lock_path)
            raise
        return cls(t, staging, lock_fd, lock_path)

    @staticmethod
    def _clean(target: Path) -> None:
        """Undo what a killed run left next to ``target`` (the lock is held)."""
        pattern = _staging_re(target.name)
        left = sorted(p for p in target.parent.iterdir() if pattern.fullmatch(p.name))
        aside = [p for p in left if p.name.endswith(".old")]
        if not target.exists() and aside:  # killed between the two renames of the fallback
            os.rename(aside[0], target)
            left.remove(aside[0])
        for p in left:
            shutil.rmtree(p, ignore_errors=True)

    # -- writing ------------------------------------------------------------------------

    def place(self, final: str | os.PathLike[str]) -> Path:
        """Where to write the file that :meth:`commit` puts at ``final``.

        Args:
            final: a bare file name or a path inside the set's folder (a file of the set), or any
                other path (staged too, and moved into place by :meth:`commit` after the folder).

        Returns:
            The staged path to write (its folder exists).
        """
        f = Path(final)
        if not f.is_absolute() and f.parent == Path("."):
            f = self.target / f
        f = Path(os.path.abspath(f))
        try:
            rel = f.relative_to(self.target)
        except ValueError:
            staged = self._external_dir / f"{len(self._external)}{f.suffix}"
            staged.parent.mkdir(exist_ok=True)
            self._external.append((staged, f))
            return staged
        p = self.staging / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def final(self, staged: str | os.PathLike[str]) -> Path:
        """The final path of a staged path (to name it in messages)."""
        s = Path(staged)
        for st, f in self._external:
            if s.parent == st.parent and (s == st or s.name.startswith(f"{st.name}.")):
                return f
        try:
            return self.target / s.relative_to(self.staging)
        except ValueError:
            return s

    def commit(self, **info: Any) -> list[Path]:
        """Make the staged files the set (module docstring, step 3).

        Args:
            **info: recorded in the manifest (e.g. ``command``, ``scenario``).

        Returns:
            The final paths of the files written.
        """
        if self.committed:
            raise WipingError(f"the outputs in {self.target} are committed already")
        done = [(s, f) for s, f in self._external if s.exists()]
        for staged, _ in done:
            _fsync(staged)
        names = set_files(self.staging)
        files = {}
        for name in names:
            p = self.staging / name
            _fsync(p)
            files[name] = file_entry(p)
        write_manifest(self.staging, self.run_id, files, [f for _, f in done], info)
        _fsync(self.staging)
        self._swap()
        for staged, final in done:
            self._move(staged, final)
        return [self.target / n for n in names] + [f for _, f in done]

    def _swap(self) -> None:
        target, staging = self.target, self.staging
        if target.exists():
            if _exchange(staging, target):
                self.committed = True  # staging now holds the old set; close() removes it
            else:
                aside = staging.with_name(staging.name + ".old")
                os.rename(target, aside)
                os.rename(staging, target)
                self.committed = True
                shutil.rmtree(aside, ignore_errors=True)
        else:
            os.rename(staging, target)
            self.committed = True
        _fsync(target.parent)

    @staticmethod
    def _move(staged: Path, final: Path) -> None:
        final.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.replace(staged, final)
        except OSError as exc:
            if exc.errno != errno.EXDEV:
                raise
            with atomic_path(final) as tmp:  # another file system: copy, then rename there
                shutil.copyfile(staged, tmp)
        _fsync(final.parent)

    def close(self) -> None:
        """Remove the staging folder (the old set after a swap, the unfinished one otherwise) and
        release the lock. Idempotent."""
        self._finalizer()

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _release(staging: Path, external: Path, lock_fd: int | None, lock_path: Path) -> None:
    shutil.rmtree(staging, ignore_errors=True)
    shutil.rmtree(external, ignore_errors=True)
    unlock_folder(lock_fd, lock_path)


_OPEN: weakref.WeakSet[OutputSet] = weakref.WeakSet()
"""The sets of this process not yet closed (to name their files in error messages)."""


@contextlib.contextmanager
def output_set(target: str | os.PathLike[str], **info: Any) -> Iterator[OutputSet]:
    """:meth:`OutputSet.open` and, when the block ends normally, :meth:`OutputSet.commit`."""
    with OutputSet.open(target) as outputs:
        yield outputs
        if not outputs.committed:
            outputs.commit(**info)


def describe_error(exc: OSError) -> str:
    """A one-line message for an :class:`OSError`, naming the file (a staged file of an open set
    by its final path)."""
    where = exc.filename
    if where is None:
        return os_reason(exc)
    for outputs in list(_OPEN):
        final = outputs.final(where)
        if final != Path(where):
            return f"cannot write {final}: {os_reason(exc)}"
    return f"{os_reason(exc)}: {where}"


__all__ = [
    "MANIFEST",
    "OUTPUT_SUFFIXES",
    "OutputSet",
    "check_folder",
    "check_new_file",
    "describe_error",
    "output_set",
    "read_manifest",
    "verify",
]
