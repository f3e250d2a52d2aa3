"""Fault injection on the real command: an output folder always holds one complete set.

A ``wiping run tilted_compare`` (two of its runs, ``--rerun save``, figures) is killed with
SIGKILL at moments spread over the run and its write phase, and interrupted with SIGINT while
writing; afterwards its ``--out`` folder must equal, file for file, either the set that was there
before or the new run's set (the reference: the same command run to the end elsewhere; ``.rrd``
files, which are not byte-reproducible, are checked against the folder's manifest instead). Two
runs into one folder: the second is refused with one line and the folder holds the first's set.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from wiping.app.manifest import MANIFEST, verify

ROOT = Path(__file__).resolve().parents[1]
BASE = ["run", "tilted_compare", "--quiet", "--rerun", "save"]
SETS = ["task.periods=1", "task.period_s=1.0", "task.demo_periods=1", "methods=['direct','diff']"]
SHORT = [arg for s in SETS for arg in ("--set", s)]

Snapshot = dict[str, bytes]


def start(out: Path, seed: int, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "wiping", *BASE, *SHORT, "--set", f"seed={seed}", *extra,
         "--out", str(out)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def snapshot(folder: Path) -> Snapshot:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def same_set(folder: Snapshot, reference: Snapshot) -> bool:
    """The same files with the same bytes, but for the run id in the manifest and the .rrd
    recordings (checked against the manifest by :func:`verify`)."""
    if sorted(folder) != sorted(reference):
        return False
    return all(
        folder[name] == reference[name]
        for name in folder
        if name != MANIFEST and not name.endswith(".rrd")
    )


def staging_folders(out: Path) -> set[Path]:
    pattern = re.compile(rf"\.{re.escape(out.name)}\.wiping-[0-9a-f]{{8}}")
    return {p for p in out.parent.iterdir() if pattern.fullmatch(p.name)}


def run_id(out: Path) -> str | None:
    try:
        return str(json.loads((out / MANIFEST).read_text())["run_id"])
    except (OSError, ValueError):
        return None


@pytest.fixture(scope="module")
def references_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("references")


@pytest.fixture(scope="module")
def references(references_dir: Path) -> dict[int, Snapshot]:
    """The complete set of seed 1 and of seed 2, each run to the end in a folder of its own."""
    base = references_dir
    procs = {seed: start(base / f"seed{seed}", seed) for seed in (1, 2)}
    out = {}
    for seed, proc in procs.items():
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        assert verify(base / f"seed{seed}")
        out[seed] = snapshot(base / f"seed{seed}")
    assert out[1]["metrics.json"] != out[2]["metrics.json"]
    return out


def wait_until(proc: subprocess.Popen[str], condition: Callable[[], bool]) -> bool:
    """Poll ``condition`` every millisecond until it holds (True) or the process ends (False)."""
    while proc.poll() is None:
        if condition():
            return True
        time.sleep(0.001)
    return False


def condition(out: Path, trigger: str, arg: str) -> Callable[[], bool]:
    """When to interrupt a run writing into ``out``: ``after`` ``arg`` seconds, when its new
    staging folder holds the file ``arg`` (``staged``), or when its set is in place
    (``swapped``: the folder's run id changed)."""
    t0, before, old_id = time.monotonic(), staging_folders(out), run_id(out)
    if trigger == "after":
        return lambda: time.monotonic() - t0 >= float(arg)
    if trigger == "staged":
        return lambda: any((s / arg).exists() for s in staging_folders(out) - before)
    return lambda: run_id(out) not in (old_id, None)


@pytest.mark.slow
def test_a_killed_or_interrupted_run_leaves_the_old_set_or_the_new_one(
    tmp_path: Path, references: dict[int, Snapshot], references_dir: Path
) -> None:
    out = tmp_path / "out"
    shutil.copytree(references_dir / "seed1", out)  # a complete set of seed 1
    seed = 1  # the seed of the set in the folder
    # (trigger, signal): kill when the trigger holds; each run writes the other seed's set
    moments: list[tuple[str, str, int]] = [
        ("after", "0.6", signal.SIGKILL),  # building the first cell
        ("staged", "direct.rrd", signal.SIGKILL),  # the first run is recording
        ("staged", "diff.rrd", signal.SIGINT),  # Ctrl-C while the last one is recording
        ("staged", "direct.npz", signal.SIGKILL),  # the write phase begins
        ("staged", "direct_force_vs_x.png", signal.SIGKILL),  # figures
        ("staged", "compare.png", signal.SIGINT),  # Ctrl-C while writing the last figure
        ("staged", MANIFEST, signal.SIGKILL),  # about to swap
        ("swapped", "", signal.SIGKILL),  # the new set is in; the old one being removed
    ]
    outcomes: list[tuple[str, str, str, str]] = []
    for trigger, arg, sig in moments:
        old, new = snapshot(out), 3 - seed
        when = condition(out, trigger, arg)
        proc = start(out, new)
        hit = wait_until(proc, when)  # False: it ended first (a moment of a few milliseconds)
        if hit:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        now = snapshot(out)
        if now == old:
            outcome = "old"
        else:
            assert same_set(now, references[new]), f"{trigger} {arg}: a mixed folder"
            assert verify(out), f"{trigger} {arg}: files do not match the manifest"
            outcome, seed = "new", new
        outcomes.append((trigger, arg, sig.name if hit else "none", outcome))
        if not hit:
            assert proc.returncode == 0, err
        elif sig == signal.SIGINT:
            assert proc.returncode == 130, err
            assert err.strip().splitlines()[-1] == "wiping: interrupted", err
            assert not staging_folders(out)  # Ctrl-C removes its staging folder at once
        else:
            assert proc.returncode == -signal.SIGKILL
    # deterministic whatever the timing: too early for the new set, and after its swap
    print(outcomes)
    assert outcomes[0][-1] == "old"
    assert outcomes[-1][-1] == "new"
    # the next run into the folder removes what the killed ones left and writes its set
    last = start(out, 3 - seed)
    assert last.wait(timeout=300) == 0
    assert same_set(snapshot(out), references[3 - seed]) and verify(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.slow
def test_a_second_run_into_the_same_folder_is_refused_and_the_first_set_stays(
    tmp_path: Path, references: dict[int, Snapshot]
) -> None:
    out = tmp_path / "out"
    first = start(out, 1)
    assert wait_until(first, lambda: bool(staging_folders(out)))
    # The first run is stopped (SIGSTOP) while the second tries the folder: a short run may
    # otherwise end before the second one has started, however long it is waited for.
    first.send_signal(signal.SIGSTOP)
    try:
        second = subprocess.run(
            [sys.executable, "-m", "wiping", *BASE, *SHORT, "--no-figures", "--set", "seed=2",
             "--out", str(out)],
            cwd=ROOT, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
    finally:
        first.send_signal(signal.SIGCONT)
    assert second.returncode == 2
    assert second.stderr == (
        f"wiping: error: --out {out}: in use by another wiping run (pid {first.pid}); wait for "
        "it to finish or choose another folder\n"
    )
    assert first.wait(timeout=300) == 0
    assert same_set(snapshot(out), references[1]) and verify(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert os.listdir(out)  # the set, not an empty folder
