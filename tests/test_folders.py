"""Output folder checks: what can be an output folder or file, and what a folder may hold to be
replaced; each failure is one line naming the option and the path."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from wiping.app.folders import check_new_file
from wiping.app.manifest import MANIFEST
from wiping.app.outputs import OutputSet
from wiping.errors import WipingError

from helpers import listing, write_set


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


def test_check_new_file_tries_to_write(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Permissions alone can say yes where no file can be made (a read-only mount, /proc, root):
    a file is created and removed in the folder, and its failure is the one line."""
    import tempfile

    def read_only(*args: object, **kwargs: object) -> tuple[int, str]:
        raise OSError(30, "Read-only file system")

    check_new_file(tmp_path / "ok.mp4")
    assert list(tmp_path.iterdir()) == []  # the trial file is gone
    monkeypatch.setattr(tempfile, "mkstemp", read_only)
    with pytest.raises(WipingError) as info:
        check_new_file(tmp_path / "new" / "v.mp4", "--video")
    assert str(info.value) == (
        f"--video {tmp_path / 'new' / 'v.mp4'}: cannot write in {tmp_path}: Read-only file system"
    )
    assert list(tmp_path.iterdir()) == []
