"""The manifest of an output set: what it records, and the verification of a folder against it."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from wiping.app.manifest import (
    MANIFEST,
    file_entry,
    read_manifest,
    set_files,
    verify,
    write_manifest,
)


def make_set(folder: Path, files: dict[str, bytes]) -> None:
    for name, data in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    entries = {name: file_entry(folder / name) for name in set_files(folder)}
    write_manifest(folder, "0123abcd", entries, [Path("/v/run.mp4")], {"command": "test"})


def test_the_manifest_lists_each_file_with_its_size_and_hash(tmp_path: Path) -> None:
    make_set(tmp_path, {"metrics.json": b"{}", "figs/a.png": b"png"})
    text = (tmp_path / MANIFEST).read_text()
    assert text.endswith("}\n")
    manifest = json.loads(text)
    assert list(manifest) == ["format", "run_id", "command", "files", "external"]
    assert manifest["format"] == 1 and manifest["run_id"] == "0123abcd"
    assert manifest["external"] == ["/v/run.mp4"]
    assert manifest["files"]["figs/a.png"] == {
        "size": 3,
        "sha256": hashlib.sha256(b"png").hexdigest(),
    }
    assert read_manifest(tmp_path) == manifest
    assert verify(tmp_path)


def test_a_changed_missing_or_added_file_fails_the_verification(tmp_path: Path) -> None:
    for case in ("changed", "missing", "added"):
        folder = tmp_path / case
        make_set(folder, {"metrics.json": b"{}", "a.npz": b"A"})
        if case == "changed":
            (folder / "a.npz").write_bytes(b"B")
        elif case == "missing":
            (folder / "a.npz").unlink()
        else:
            (folder / "b.npz").write_bytes(b"B")
        assert not verify(folder), case


def test_no_or_an_unreadable_manifest_is_none(tmp_path: Path) -> None:
    assert read_manifest(tmp_path) is None and not verify(tmp_path)
    (tmp_path / MANIFEST).write_text("not json")
    assert read_manifest(tmp_path) is None
    (tmp_path / MANIFEST).write_text('{"files": []}')
    assert read_manifest(tmp_path) is None
