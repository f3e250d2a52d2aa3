"""Atomic outputs: the old file survives any failure, no temp files are left behind."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
import pytest

import wiping.util.atomic
from wiping.util.atomic import (
    atomic_path,
    atomic_save_npz,
    atomic_write_bytes,
    atomic_write_text,
    dump_json,
    dumps_json,
)


def listing(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir())


def test_write_text_and_bytes(tmp_path: Path) -> None:
    p = tmp_path / "a.txt"
    atomic_write_text(p, "héllo\n")
    assert p.read_text(encoding="utf-8") == "héllo\n"
    atomic_write_bytes(p, b"\x00\x01")
    assert p.read_bytes() == b"\x00\x01"
    assert listing(tmp_path) == ["a.txt"]


def test_new_file_has_normal_permissions(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "p.txt", "x")
    finally:
        os.umask(umask)
    assert (tmp_path / "p.txt").stat().st_mode & 0o777 == 0o644


def test_parent_directories_created(tmp_path: Path) -> None:
    p = tmp_path / "out" / "run" / "m.txt"
    atomic_write_text(p, "x")
    assert p.read_text() == "x"


def test_atomic_path_keeps_extension_and_renames(tmp_path: Path) -> None:
    target = tmp_path / "fig.png"
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp != target
        assert tmp.name.startswith(".fig.")
        tmp.write_bytes(b"png")
        assert not target.exists()
    assert target.read_bytes() == b"png"
    assert listing(tmp_path) == ["fig.png"]


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_writer_raising_midway_leaves_old_file_and_no_temp(
    tmp_path: Path, exc: type[BaseException]
) -> None:
    target = tmp_path / "video.mp4"
    target.write_bytes(b"old")
    with pytest.raises(exc), atomic_path(target) as tmp:
        tmp.write_bytes(b"half a vid")
        raise exc()
    assert target.read_bytes() == b"old"
    assert listing(tmp_path) == ["video.mp4"]


def test_failed_first_write_creates_nothing(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "new.rrd"):
        raise RuntimeError
    assert listing(tmp_path) == []


def test_save_npz_exact_name_and_round_trip(tmp_path: Path) -> None:
    p = tmp_path / "run.data"  # no .npz suffix is appended
    atomic_save_npz(p, t=np.arange(4.0), path=np.ones((2, 3)))
    with np.load(p) as z:
        assert sorted(z.files) == ["path", "t"]
        np.testing.assert_array_equal(z["t"], np.arange(4.0))
        assert z["path"].shape == (2, 3)
    assert listing(tmp_path) == ["run.data"]


def test_dumps_json_deterministic_sorted_nan_null() -> None:
    obj = {"b": [1.0, math.nan, (2, math.inf)], "a": {"y": np.float64(0.1), "x": np.int64(3)}}
    text = dumps_json(obj)
    assert text == dumps_json(dict(reversed(list(obj.items()))))
    assert json.loads(text) == {"a": {"x": 3, "y": 0.1}, "b": [1.0, None, [2, None]]}
    assert text.index('"a"') < text.index('"b"') and text.endswith("}\n")
    assert "0.1" in text and "NaN" not in text
    assert json.loads(dumps_json(1 / 3)) == 1 / 3  # floats round-trip exactly (repr)


def test_dumps_json_rejects_unknown_types() -> None:
    with pytest.raises(TypeError, match="cannot encode object"):
        dumps_json({"a": object()})


def test_dump_json_writes_file(tmp_path: Path) -> None:
    p = tmp_path / "metrics.json"
    dump_json(p, {"runs": {"a": {"status": "ok"}}})
    assert json.loads(p.read_text()) == {"runs": {"a": {"status": "ok"}}}


class _InterruptingMapping(Mapping[str, object]):
    """A mapping that is interrupted (Ctrl-C) while its third item is being encoded."""

    def __iter__(self) -> Iterator[str]:
        return iter(["a", "b", "c", "d"])

    def __len__(self) -> int:
        return 4

    def __getitem__(self, key: str) -> object:
        if key == "c":
            raise KeyboardInterrupt
        return 1.0


def test_interrupted_dump_json_while_encoding_keeps_old_file(tmp_path: Path) -> None:
    p = tmp_path / "metrics.json"
    dump_json(p, {"old": True})
    with pytest.raises(KeyboardInterrupt):
        dump_json(p, {"runs": _InterruptingMapping()})
    assert json.loads(p.read_text()) == {"old": True}
    assert listing(tmp_path) == ["metrics.json"]


@pytest.mark.parametrize("stage", ["fsync", "replace"])
def test_interrupted_dump_json_while_writing_keeps_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, stage: str
) -> None:
    """Ctrl-C after the data is in the temp file but before it replaces the target."""
    p = tmp_path / "metrics.json"
    dump_json(p, {"old": True})

    def interrupt(*args: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(wiping.util.atomic.os, stage, interrupt)
    with pytest.raises(KeyboardInterrupt):
        dump_json(p, {"new": [1, 2, 3]})
    monkeypatch.undo()
    assert json.loads(p.read_text()) == {"old": True}
    assert listing(tmp_path) == ["metrics.json"]
