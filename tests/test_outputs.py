"""Output sets: a folder is replaced as a whole, checked and locked first (test_folders.py,
test_locks.py), and cleaned after a killed run; what goes wrong is one line naming the folder."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

import wiping.app.outputs as outputs_mod
from wiping.app.manifest import MANIFEST, verify
from wiping.app.outputs import OutputSet, describe_error

from helpers import listing, write_set


def test_a_new_folder_gets_the_files_and_a_manifest(tmp_path: Path) -> None:
    target = tmp_path / "out"
    written = write_set(target, {"metrics.json": "{}", "a.npz": "A"})
    assert written == [target / "a.npz", target / "metrics.json"]
    assert listing(target) == [MANIFEST, "a.npz", "metrics.json"]
    assert listing(tmp_path) == ["out"]  # no staging folder, no lock file left
    manifest = json.loads((target / MANIFEST).read_text())
    assert manifest["command"] == "test" and sorted(manifest["files"]) == ["a.npz", "metrics.json"]
    assert manifest["files"]["a.npz"]["size"] == 1
    assert verify(target)


def test_the_old_set_is_replaced_as_a_whole(tmp_path: Path) -> None:
    target = tmp_path / "out"
    write_set(target, {"metrics.json": "old", "old_only.png": "x"})
    write_set(target, {"metrics.json": "new", "b.npz": "B"})
    assert listing(target) == [MANIFEST, "b.npz", "metrics.json"]
    assert (target / "metrics.json").read_text() == "new"
    assert listing(tmp_path) == ["out"] and verify(target)


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_leaving_without_commit_keeps_the_old_set(tmp_path: Path, exc: type[BaseException]) -> None:
    target = tmp_path / "out"
    write_set(target, {"metrics.json": "old"})
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    with pytest.raises(exc), OutputSet.open(target) as out:
        out.place("metrics.json").write_text("half")
        raise exc()
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before
    assert listing(tmp_path) == ["out"]
    write_set(target, {"metrics.json": "again"})  # the lock was released


def test_a_dropped_set_cleans_up_when_collected(tmp_path: Path) -> None:
    out = OutputSet.open(tmp_path / "out")
    out.place("x.json").write_text("1")
    del out  # an interrupted caller that never closed it
    assert listing(tmp_path) == []


def test_what_a_killed_run_left_is_removed_by_the_next(tmp_path: Path) -> None:
    target = tmp_path / "out"
    write_set(target, {"metrics.json": "old"})
    for name in (".out.wiping-0123abcd", ".out.wiping-89abcdef.external"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "metrics.json").write_text("partial")
    (tmp_path / ".out.lock").write_text("12345\n")  # a killed holder's lock file
    (tmp_path / ".other.wiping-0123abcd").mkdir()  # another folder's: not touched
    write_set(target, {"metrics.json": "new"})
    assert listing(tmp_path) == [".other.wiping-0123abcd", "out"]


def test_without_an_atomic_exchange_the_old_set_is_renamed_aside_then_restored(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(outputs_mod, "_exchange", lambda a, b: False)
    target = tmp_path / "out"
    write_set(target, {"metrics.json": "old"})
    write_set(target, {"metrics.json": "new"})
    assert (target / "metrics.json").read_text() == "new" and listing(tmp_path) == ["out"]
    # killed between its two renames: the old set is aside and the folder missing
    os.rename(target, tmp_path / ".out.wiping-0123abcd.old")
    (tmp_path / ".out.wiping-fedcba98").mkdir()
    with OutputSet.open(target):  # puts the old set back, removes the unfinished one
        assert (target / "metrics.json").read_text() == "new"
        assert sorted(listing(tmp_path))[:1] == [".out.lock"]
    assert listing(tmp_path) == ["out"]


def test_a_file_outside_the_folder_is_staged_and_moved_in_after_the_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target, video = tmp_path / "out", tmp_path / "videos" / "run.mp4"
    with OutputSet.open(target) as out:
        staged = out.place(video)
        assert staged.parent.name.endswith(".external") and staged.suffix == ".mp4"
        staged.write_bytes(b"video")
        assert out.final(staged) == video
        assert out.final(out.place("m.json")) == target / "m.json"
        written = out.commit()
    assert video.read_bytes() == b"video" and video in written
    assert listing(tmp_path) == ["out", "videos"]
    assert json.loads((target / MANIFEST).read_text())["external"] == [str(video)]
    # on another file system: copied next to it, then renamed
    real = os.replace

    def cross_device(a: object, b: object) -> None:
        if Path(str(a)).parent.name.endswith(".external"):
            raise OSError(errno.EXDEV, "Invalid cross-device link")
        real(a, b)  # type: ignore[arg-type]

    monkeypatch.setattr(os, "replace", cross_device)
    with OutputSet.open(target) as out:
        out.place(video).write_bytes(b"second")
        out.commit()
    assert video.read_bytes() == b"second" and listing(video.parent) == ["run.mp4"]


def test_errors_name_the_final_file_not_the_staging_one(tmp_path: Path) -> None:
    with OutputSet.open(tmp_path / "out") as out:
        staged = out.place("metrics.json")
        exc = OSError(errno.ENOSPC, "No space left on device", str(staged))
        assert describe_error(exc) == (
            f"cannot write {tmp_path / 'out' / 'metrics.json'}: No space left on device"
        )
    other = OSError(errno.EACCES, "Permission denied", "/somewhere")
    assert describe_error(other) == "Permission denied: /somewhere"
