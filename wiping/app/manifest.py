"""The manifest of an output set: what a set holds, written last, and its verification.

A set's folder holds its files and :data:`MANIFEST`, a JSON object ``{"format", "run_id",
...info, "files": {name: {"size", "sha256"}}, "external": [paths]}``: every file of the folder
(by its path relative to it) with its size and SHA-256, and the files of the set written outside
the folder. :class:`~wiping.app.outputs.OutputSet` writes it once every file is on disk, so a
folder with a manifest that :func:`verify` accepts holds a complete set.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from wiping.util.atomic import atomic_write_text

MANIFEST = ".wiping-set.json"
"""The manifest of a set, written last: ``{"format", "run_id", "files": {name: {"size",
"sha256"}}, "external": [paths], ...}``."""


def set_files(root: Path) -> list[str]:
    """Relative paths of the regular files under ``root``, sorted."""
    out = []
    for d, dirs, names in os.walk(root):
        dirs.sort()
        for n in names:
            out.append(Path(d, n).relative_to(root).as_posix())
    return sorted(out)


def sha256(path: Path) -> str:
    """The SHA-256 of the file ``path``, in hex."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def file_entry(path: Path) -> dict[str, Any]:
    """The manifest's entry of the file ``path``: its size and SHA-256."""
    return {"size": path.stat().st_size, "sha256": sha256(path)}


def write_manifest(
    folder: Path,
    run_id: str,
    files: dict[str, dict[str, Any]],
    external: list[Path],
    info: dict[str, Any],
) -> None:
    """Write the manifest of the set in ``folder`` (atomically).

    Args:
        folder: the set's folder (its staging folder, before the swap).
        run_id: the id of the run that wrote the set.
        files: each file of the folder (relative path) → its :func:`file_entry`.
        external: the files of the set outside the folder, at their final paths.
        info: recorded besides (e.g. ``command``, ``scenario``).
    """
    manifest: dict[str, Any] = {
        "format": 1,
        "run_id": run_id,
        **info,
        "files": files,
        "external": [str(f) for f in external],
    }
    atomic_write_text(folder / MANIFEST, json.dumps(manifest, indent=2) + "\n")


def read_manifest(folder: Path) -> dict[str, Any] | None:
    """The manifest of the set in ``folder``, or ``None`` (no set, or an unreadable manifest)."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and isinstance(data.get("files"), dict) else None


def verify(folder: Path) -> bool:
    """Whether ``folder`` holds exactly the files its manifest lists, with their contents."""
    manifest = read_manifest(folder)
    if manifest is None:
        return False
    listed = manifest["files"]
    if sorted([*listed, MANIFEST]) != set_files(folder):
        return False
    return all(
        (folder / name).stat().st_size == meta["size"] and sha256(folder / name) == meta["sha256"]
        for name, meta in listed.items()
    )


__all__ = [
    "MANIFEST",
    "file_entry",
    "read_manifest",
    "set_files",
    "sha256",
    "verify",
    "write_manifest",
]
