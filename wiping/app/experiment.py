"""Load a scenario, run all its methods, and write the outputs.

``wiping.run(scenario)`` is the library entry point; :func:`run_cli` adds the command
line's outputs: ``metrics.json``, one ``<run>.npz`` per run, figures, and optionally a
Rerun recording, a video, or MuJoCo's interactive viewer.

Outputs are one set (:mod:`wiping.app.outputs`): the files of a run (``metrics.json``, the
``.npz`` series, the figures, ``--rerun save`` recordings and a ``--video`` inside the folder)
are written into a hidden staging folder next to the output folder and swapped in as a whole
when everything is written, so that after an interruption (Ctrl-C, SIGKILL) or a race the
folder holds either the complete old set or the complete new one. The output folder is checked
and locked before the first run starts: a second run into the same folder is refused at once
(one line, exit 2), as is a folder that is not writable or holds files other than outputs. A
``--video`` outside the folder is staged too and moved into place right after the swap.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wiping.analysis.metrics import run_metrics
from wiping.analysis.ratings import governor_note
from wiping.app.folders import check_new_file
from wiping.app.outputs import OutputSet
from wiping.config.io import to_mapping
from wiping.config.load import load_scenario
from wiping.config.scenario import Scenario, scenario_runs
from wiping.errors import WipingError
from wiping.runner import JOINT_SPEED_LIMIT, RunResult, simulate
from wiping.util.atomic import atomic_save_npz, dump_json

if TYPE_CHECKING:
    from wiping.app.taps import Tap
    from wiping.cell import WipingCell
    from wiping.perception import CameraFrame

ENDED: dict[str, str] = {
    "diverged": "diverged",
    JOINT_SPEED_LIMIT: "was stopped at the joint-speed limit",
}
"""How the command's message words a run that did not end ``ok``, by its status."""


def run_method(scenario: Scenario, method: str, **kwargs: Any) -> RunResult:
    """Run ``scenario`` with force law ``method`` and read the run's metrics: the closed loop
    (:func:`wiping.runner.simulate`, which takes the keyword arguments: ``name``, ``on_tick``,
    ``progress``, ``on_frame``, ``visual``), then :func:`wiping.analysis.metrics.run_metrics`
    (``metrics.json``'s entry of the run, with the dirt replay's wall time as
    ``coverage_seconds`` when there is a dirt layer)."""
    t0 = time.perf_counter()
    result = simulate(scenario, method, **kwargs)
    result.metrics = run_metrics(scenario, result.series, result.coached_periods)
    if result.dirt_seconds is not None:
        result.metrics["coverage_seconds"] = result.dirt_seconds
    result.wall_seconds = time.perf_counter() - t0
    return result


@dataclass
class ScenarioResult:
    """All runs of one scenario."""

    scenario: Scenario
    runs: dict[str, RunResult] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return all(r.status == "ok" for r in self.runs.values())

    def metrics(self) -> dict[str, Any]:
        """The content of ``metrics.json``."""
        return {
            "scenario": self.scenario.name,
            "config": to_mapping(self.scenario),
            "runs": {name: r.summary() for name, r in self.runs.items()},
        }


def run(
    scenario: Scenario | str | Path, sets: Sequence[str] | str | None = (), **kwargs: Any
) -> ScenarioResult:
    """Run every method of ``scenario`` (a :class:`Scenario`, or a TOML path plus overrides).

    Extra keyword arguments go to :func:`run_method`.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, sets)
    result = ScenarioResult(scenario)
    for name, method, run_scenario in scenario_runs(scenario):
        result.runs[name] = run_method(run_scenario, method, name=name, **kwargs)
    return result


def format_table(result: ScenarioResult) -> str:
    """A plain-text table of the main metrics per run."""
    cols = ("RMS1", "RMS10", "RMS20", "RMSlast")
    wide = max([9, *(len(r.status) for r in result.runs.values())])  # joint_speed_limit
    head = f"{'run':20s} {'status':{wide}s} " + " ".join(f"{c:>7s}" for c in cols)
    head += f" {'H':>6s} {'contact':>7s} {'to1N':>5s}"
    lines = [head, "-" * len(head)]

    def at(rms: list[float], k: int) -> str:
        return f"{rms[k - 1]:7.3f}" if len(rms) >= k else f"{'-':>7s}"

    for name, r in result.runs.items():
        m = r.metrics
        rms = m["force_rms_per_period"]
        h = m["hysteresis"]
        p1 = m["periods_to_1N"]
        lines.append(
            f"{name:20s} {r.status:{wide}s} {at(rms, 1)} {at(rms, 10)} {at(rms, 20)} "
            f"{(f'{rms[-1]:7.3f}' if rms else '      -')} "
            f"{(f'{h:6.2f}' if h is not None else '     -')} {m['contact_fraction']:7.3f} "
            f"{(p1 if p1 is not None else '-')!s:>5s}"
        )
        if r.reason:
            lines.append(f"  {name}: {r.reason}")
        note = governor_note(m)
        if note is not None:
            lines.append(f"  {name}: {note}")
    return "\n".join(lines)


def write_files(result: ScenarioResult, folder: Path, figures: bool = True) -> None:
    """``metrics.json``, ``<run>.npz`` per run, and figures, into ``folder`` (as they are)."""
    for name, r in result.runs.items():
        arrays = {k: np.asarray(v) for k, v in r.series.items()}
        atomic_save_npz(folder / f"{name}.npz", **arrays)
    if figures:
        from wiping.analysis.figures import make_figures

        make_figures(result.scenario, result.runs, folder)
    dump_json(folder / "metrics.json", result.metrics())


def write_outputs(result: ScenarioResult, out: Path, figures: bool = True) -> list[Path]:
    """``metrics.json``, ``<run>.npz`` per run, and figures, as one set replacing the folder
    ``out`` (module docstring); returns the paths written."""
    with OutputSet.open(out, label="output folder") as outputs:
        write_files(result, outputs.staging, figures)
        return outputs.commit(command="write_outputs", scenario=result.scenario.name)


def video_paths(video: Path, methods: Sequence[str]) -> dict[str, Path]:
    """The video file of each method, checked before the run.

    Args:
        video: the ``--video`` path (``.mp4``).
        methods: the scenario's methods.

    Returns:
        Method → absolute path: ``video`` itself for one method, ``<stem>_<method>.mp4`` for
        several.

    Raises:
        WipingError: not an ``.mp4``, or not writable (:func:`wiping.app.folders.check_new_file`).
    """
    if video.suffix.lower() != ".mp4":
        raise WipingError(f"--video must be a file name ending in .mp4, got {str(video)!r}")
    several = len(methods) > 1
    paths = {
        m: video.with_name(f"{video.stem}_{m}{video.suffix}") if several else video for m in methods
    }
    return {m: check_new_file(p, "--video") for m, p in paths.items()}


def _run_with_taps(
    scenario: Scenario, method: str, name: str, taps: list[Tap], quiet: bool
) -> RunResult:
    """One run ``name`` of ``scenario`` with its taps on every tick and a progress bar."""
    from wiping.app.progress import Progress

    def on_tick(cell: WipingCell, t: float) -> None:
        for tap in taps:
            tap.tick(cell, t)

    def on_frame(frame: CameraFrame) -> None:
        for tap in taps:
            tap.frame(frame)

    with Progress(1.0, f"{scenario.name}/{name}", quiet=quiet) as bar:
        last = [0.0]

        def progress(frac: float) -> None:
            bar.update(frac - last[0])
            last[0] = frac

        result = run_method(
            scenario,
            method,
            name=name,
            progress=progress,
            on_tick=on_tick if taps else None,
            on_frame=on_frame if taps else None,
        )
    for tap in taps:
        tap.finish(result)
    return result


def run_cli(
    path: Path,
    *,
    sets: Sequence[str] = (),
    out: Path | None = None,
    rerun: str | None = None,
    rerun_host: str | None = None,
    rerun_port: str | None = None,
    rerun_web_port: str | None = None,
    video: Path | None = None,
    viewer: bool = False,
    quiet: bool = False,
    figures: bool = True,
) -> int:
    """``wiping run``: returns the exit code (0 ok, 1 a run diverged or was stopped at the
    joint-speed limit)."""
    from wiping.app.taps import RerunSession, VideoTap, ViewerTap

    scenario = load_scenario(path, sets)
    if scenario.coaching.uses_camera:  # one line before anything runs where GL is missing
        from wiping.perception import check_offscreen_gl

        check_offscreen_gl()
    if viewer:
        ViewerTap()  # fails early, with a clear message, where there is no display
        # the person at the viewer is the tutor: no simulated pushes
        scenario = dataclasses.replace(
            scenario, coaching=dataclasses.replace(scenario.coaching, pushes=[])
        )
    out = out or Path("out") / scenario.name
    videos = video_paths(video, [name for name, _, _ in scenario_runs(scenario)]) if video else {}
    outputs = OutputSet.open(out)  # checked and locked before anything runs (module docstring)
    try:
        # the --rerun* options (and serve's ports) are checked before anything runs too; save
        # mode writes its .rrd files into the staged set
        session = RerunSession.open(
            rerun, outputs.staging, host=rerun_host, port=rerun_port, web_port=rerun_web_port
        )
        result = ScenarioResult(scenario)
        for name, method, run_scenario in scenario_runs(scenario):
            taps: list[Tap] = []
            if session is not None:
                taps.append(session.tap(name))
            if video is not None:
                taps.append(VideoTap(outputs.place(videos[name])))
            if viewer:
                taps.append(ViewerTap())
            result.runs[name] = _run_with_taps(run_scenario, method, name, taps, quiet)
        write_files(result, outputs.staging, figures=figures)
        outputs.commit(command="run", scenario=scenario.name)
    finally:
        outputs.close()
    if not quiet:
        print(format_table(result))
        if session is not None:
            print(f"rerun: {session.seconds:.2f} s spent recording")
        print(f"outputs in {out}")
    if session is not None:
        session.wait()  # serve: until Ctrl-C
    for name, r in result.runs.items():
        if r.status != "ok":
            print(
                f"wiping: run {name!r} {ENDED.get(r.status, r.status)}: {r.reason}", file=sys.stderr
            )
    return 0 if result.ok else 1
