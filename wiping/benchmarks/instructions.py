"""Instructions per task tick, counted by valgrind's callgrind: a speed figure that the machine's
load does not move.

Wall-clock figures (:mod:`wiping.benchmarks.runner`) on a shared 2-core machine drift by 10–50 %
from one minute to the next; callgrind counts the instructions a program executes, which are the
same for the same code, inputs and libraries whatever else runs (valgrind is a Debian package,
``apt-get install valgrind``). Fewer instructions is not the same as less time (cache misses and
the instructions' own costs differ), but for a change of Python code on the same libraries the
two move together, and a ratio of counts compares two versions without noise.

``runner_instructions_per_tick`` is the count of ``tilted_compare`` with the Diff law and the
sphere pad (``tool.pad = "sphere"``: valgrind 3.19, Debian 12's, stops with SIGILL at an AVX
instruction that MuJoCo 4.2's ``mj_collision`` executes for the flat face's contacts) run for
``long`` adaptation periods minus the same run for ``short`` periods, over the ticks between them
(set-up, settle, warm-up and imports cancel, as in :mod:`~wiping.benchmarks.runner`);
``runner_physics_instructions_per_tick`` is the part of it inside MuJoCo's ``mj_step1`` and
``mj_step2`` (the physics, its sensors included), and ``runner_physics_share`` their ratio. Each
run is a fresh process under callgrind (about 50 times slower than without: a minute or two in
all).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from wiping.benchmarks import PROGRAMS as AREA_PROGRAMS
from wiping.benchmarks.runner import SCENARIO
from wiping.config.load import load_scenario
from wiping.errors import ConfigError, WipingError

_RUN = (
    "import sys\n"
    "from wiping.config.load import load_scenario\n"
    "from wiping.app.experiment import run_method\n"
    "keys = [f'task.periods={sys.argv[2]}', 'tool.pad=sphere']\n"
    "run_method(load_scenario(sys.argv[1], keys), 'diff')\n"
)
_TOTAL = re.compile(r"Collected\s*:\s*(\d+)")
_PHYSICS = re.compile(r"^\s*([\d,]+)\s.*:(mj_step1|mj_step2)\s\[", re.MULTILINE)


PROGRAMS = AREA_PROGRAMS["instructions"]
"""The programs this benchmark runs (both from Debian's ``valgrind``)."""


def check_valgrind() -> tuple[str, str]:
    """The paths of ``valgrind`` and ``callgrind_annotate``.

    Raises:
        WipingError: one of them is not installed (one line saying what to install).
    """
    valgrind, annotate = (shutil.which(p) for p in PROGRAMS)
    if valgrind is None or annotate is None:
        raise WipingError(
            "bench --only instructions needs valgrind's callgrind: install it "
            "(apt-get install valgrind)"
        )
    return valgrind, annotate


def count(periods: int) -> tuple[int, int]:
    """Instructions of a ``periods``-period Diff run of ``tilted_compare`` in a fresh process
    under callgrind: (the whole process, inside ``mj_step1`` and ``mj_step2``)."""
    valgrind, annotate = check_valgrind()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        proc = subprocess.run(
            [valgrind, "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable,
             "-c", _RUN, str(SCENARIO), str(periods)],
            capture_output=True, text=True, check=False,
            env={**os.environ, "PYTHONHASHSEED": "0"},  # the same dict and set orders each time
        )  # fmt: skip
        total = _TOTAL.search(proc.stderr)
        if proc.returncode != 0 or total is None:
            raise WipingError(
                f"callgrind run failed (exit {proc.returncode}): {_last(proc.stderr)}"
            )
        annotated = subprocess.run(
            [annotate, "--inclusive=yes", str(out)], capture_output=True, text=True, check=False
        )
        if annotated.returncode != 0:
            raise WipingError(f"callgrind_annotate failed: {_last(annotated.stderr)}")
    physics: dict[str, int] = {}
    for n, name in _PHYSICS.findall(annotated.stdout):
        physics.setdefault(name, int(n.replace(",", "")))  # inclusive: each function once
    return int(total.group(1)), sum(physics.values())


def _last(stderr: str) -> str:
    """The last line of a program's error output that is not valgrind's own (``==pid==``)."""
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip() and not ln.startswith("==")]
    return lines[-1] if lines else "no output"


def run(short_periods: int = 1, long_periods: int = 3) -> dict[str, float]:
    """Figures of the module docstring (``short`` and ``long`` there: these period counts).

    Raises:
        ConfigError: not ``1 <= short_periods < long_periods``.
    """
    if not (isinstance(short_periods, int) and isinstance(long_periods, int)) or not (
        1 <= short_periods < long_periods
    ):
        raise ConfigError(
            f"short_periods and long_periods must be integers with 1 <= short < long, got "
            f"{short_periods!r} and {long_periods!r}"
        )
    sc = load_scenario(SCENARIO, [])
    ticks = (long_periods - short_periods) * round(sc.task.period_s * sc.control.task_hz)
    (a, pa), (b, pb) = count(short_periods), count(long_periods)
    per_tick, physics = (b - a) / ticks, (pb - pa) / ticks
    return {
        "runner_instructions_per_tick": per_tick,
        "runner_physics_instructions_per_tick": physics,
        "runner_physics_share": physics / per_tick,
    }
