"""Output sets: a folder is replaced as a whole, checked and locked first, and cleaned after a
killed run; what goes wrong is one line naming the folder."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

import wiping.app.outputs as outputs_mod
from wiping.app.outputs import MANIFEST, OutputSet, check_new_file, describe_error, verify
from wiping.errors import WipingError


def listing(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir())


def write_set(target: Path, files: dict[str, str]) -> list[Path]:
    with OutputSet.open(target) as out:
        for name, text in files.items():
            out.place(name).write_text(text)
        return out.commit(command="test")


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


def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path: Path) -> None:
    target = tmp_path / "out"
    with OutputSet.open(target), pytest.raises(WipingError) as info:
        OutputSet.open(target)
    assert str(info.value) == (
        f"--out {target}: in use by another wiping run (pid {os.getpid()}); wait for it to "
        "finish or choose another folder"
    )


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


def test_a_folder_with_other_files_is_not_replaced(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(WipingError) as info:
        OutputSet.open(tmp_path)
    assert str(info.value) == (
        f"--out {tmp_path}: holds 'notes.txt', which is not a wiping output; choose a new or "
        "empty folder (the whole folder is replaced by the new outputs)"
    )
    assert listing(tmp_path) == ["notes.txt"]
    # a set with a file added later is not replaced either
    target = tmp_path / "set"
    write_set(target, {"metrics.json": "{}"})
    (target / "plan.json").write_text("mine")
    with pytest.raises(WipingError, match=r"holds 'plan.json', which is not a wiping output"):
        OutputSet.open(target)


def test_a_folder_of_older_outputs_without_a_manifest_is_replaced(tmp_path: Path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    for name in ("metrics.json", "diff.npz", "diff.rrd", "fig.png", "v.mp4.part"):
        (target / name).write_text("old")
    write_set(target, {"metrics.json": "new"})
    assert listing(target) == [MANIFEST, "metrics.json"]


def test_bad_folders_are_one_line(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    cases = {
        str(blocker): f"--out {blocker}: exists and is not a folder",
        str(blocker / "x"): f"--out {blocker / 'x'}: {blocker} is not a folder",
        str(blocker / "x" / "y"): f"--out {blocker / 'x' / 'y'}: {blocker} is not a folder",
        "": "--out must name a folder, got ''",
        "/": "--out /: cannot be an output folder",
    }
    for target, message in cases.items():
        with pytest.raises(WipingError) as info:
            OutputSet.open(target)
        assert str(info.value).startswith(message), str(info.value)
    assert listing(tmp_path) == ["file"]


def test_a_folder_that_is_not_writable_is_found_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "out"
    target.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: real(p, mode) and Path(p) != target)
    with pytest.raises(WipingError) as info:
        OutputSet.open(target)
    assert str(info.value) == f"--out {target}: not writable (permission denied)"
    monkeypatch.setattr(os, "access", lambda p, mode: real(p, mode) and Path(p) != tmp_path)
    with pytest.raises(WipingError) as info:
        OutputSet.open(target)
    assert str(info.value) == f"--out {target}: permission denied in {tmp_path}"
    assert listing(tmp_path) == ["out"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_found_first(tmp_path: Path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    target.chmod(0o555)
    try:
        with pytest.raises(WipingError) as info:
            OutputSet.open(target)
    finally:
        target.chmod(0o755)
    assert str(info.value) == f"--out {target}: not writable (permission denied)"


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


def test_check_new_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert check_new_file(tmp_path / "a" / "b.mp4") == tmp_path / "a" / "b.mp4"
    long = tmp_path / ("x" * 300 + ".mp4")
    with pytest.raises(WipingError) as info:
        check_new_file(long)
    assert str(info.value) == f"--video {long}: file name too long (304 bytes; at most 255 here)"
    (tmp_path / "d.mp4").mkdir()
    with pytest.raises(WipingError, match=r": is a folder, not a file$"):
        check_new_file(tmp_path / "d.mp4")
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: real(p, mode) and Path(p) != tmp_path)
    with pytest.raises(WipingError) as info:
        check_new_file(tmp_path / "v.mp4")
    assert str(info.value) == f"--video {tmp_path / 'v.mp4'}: permission denied in {tmp_path}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.mp4"]


def test_a_forked_child_does_not_keep_the_folder_locked(tmp_path: Path) -> None:
    """A sweep's worker processes are forked while the folder is locked; a worker that outlives
    its killed parent must not block the next run."""
    target = tmp_path / "out"
    out = OutputSet.open(target)
    read, write = os.pipe()
    ready_read, ready_write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: say it runs, wait until the parent has tried again, leave
        os.write(ready_write, b"r")
        os.read(read, 1)
        os._exit(0)
    os.close(read)
    os.read(ready_read, 1)
    try:
        # the parent dies (SIGKILL): the kernel closes its descriptor, nothing else happens
        (fd,) = outputs_mod._HELD
        out._finalizer.detach()
        outputs_mod._HELD.discard(fd)
        os.close(fd)
        with OutputSet.open(target):  # not refused although the child still runs
            pass
    finally:
        os.write(write, b"x")
        os.waitpid(pid, 0)
        for end in (write, ready_read, ready_write):
            os.close(end)
