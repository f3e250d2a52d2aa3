"""The output folder's lock: a second writer is refused, and a forked child does not keep it."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import wiping.app.locks as locks_mod
from wiping.app.outputs import OutputSet
from wiping.errors import WipingError


def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path: Path) -> None:
    target = tmp_path / "out"
    with OutputSet.open(target), pytest.raises(WipingError) as info:
        OutputSet.open(target)
    assert str(info.value) == (
        f"--out {target}: in use by another wiping run (pid {os.getpid()}); wait for it to "
        "finish or choose another folder"
    )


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
        (fd,) = locks_mod._HELD
        out._finalizer.detach()
        locks_mod._HELD.discard(fd)
        os.close(fd)
        with OutputSet.open(target):  # not refused although the child still runs
            pass
    finally:
        os.write(write, b"x")
        os.waitpid(pid, 0)
        for end in (write, ready_read, ready_write):
            os.close(end)
