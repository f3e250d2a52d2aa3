"""Load a scenario, run all its methods, and write the outputs.

``wiping.run(scenario)`` is the library entry point; :func:`run_cli` adds the command
line's outputs: ``metrics.json``, one ``<run>.npz`` per run, figures, and optionally a
Rerun recording, a video, or MuJoCo's interactive viewer.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wiping.atomic import atomic_save_npz, dump_json
from wiping.config_io import apply_overrides, from_mapping, load_toml, to_mapping
from wiping.runner import RunResult, run_method
from wiping.scenario import Scenario, resolve_scenario

if TYPE_CHECKING:
    from wiping.cell import WipingCell
    from wiping.perception import CameraFrame


def load_scenario(path: str | Path, sets: Sequence[str] = ()) -> Scenario:
    """Read a scenario (a bundled name such as ``"flat_acquire"`` or a TOML path), apply
    ``--set``-style ``KEY=VALUE`` overrides, validate."""
    data = load_toml(resolve_scenario(path))
    data = apply_overrides(data, sets, Scenario)
    return from_mapping(Scenario, data)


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


def run(scenario: Scenario | str | Path, sets: Sequence[str] = (), **kwargs: Any) -> ScenarioResult:
    """Run every method of ``scenario`` (a :class:`Scenario`, or a TOML path plus overrides).

    Extra keyword arguments go to :func:`wiping.runner.run_method`.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, sets)
    result = ScenarioResult(scenario)
    for method in scenario.methods:
        result.runs[method] = run_method(scenario, method, name=method, **kwargs)
    return result


def format_table(result: ScenarioResult) -> str:
    """A plain-text table of the main metrics per run."""
    cols = ("RMS1", "RMS10", "RMS20", "RMSlast")
    head = f"{'run':20s} {'status':9s} " + " ".join(f"{c:>7s}" for c in cols)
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
            f"{name:20s} {r.status:9s} {at(rms, 1)} {at(rms, 10)} {at(rms, 20)} "
            f"{(f'{rms[-1]:7.3f}' if rms else '      -')} "
            f"{(f'{h:6.2f}' if h is not None else '     -')} {m['contact_fraction']:7.3f} "
            f"{(p1 if p1 is not None else '-')!s:>5s}"
        )
        if r.reason:
            lines.append(f"  {name}: {r.reason}")
    return "\n".join(lines)


def write_outputs(result: ScenarioResult, out: Path, figures: bool = True) -> list[Path]:
    """``metrics.json``, ``<run>.npz`` per run, and figures, each written atomically."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, r in result.runs.items():
        arrays = {k: np.asarray(v) for k, v in r.series.items()}
        atomic_save_npz(out / f"{name}.npz", **arrays)
        written.append(out / f"{name}.npz")
    if figures:
        from wiping.figures import make_figures

        written += make_figures(result.scenario, result.runs, out)
    dump_json(out / "metrics.json", result.metrics())
    written.append(out / "metrics.json")
    return written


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
    """``wiping run``: returns the exit code (0 ok, 1 a run diverged)."""
    from wiping.progress import Progress
    from wiping.taps import RerunSession, Tap, VideoTap, ViewerTap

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
    # checks the --rerun* options (and serve's ports) before anything runs
    session = RerunSession.open(
        rerun, out, host=rerun_host, port=rerun_port, web_port=rerun_web_port
    )
    out.mkdir(parents=True, exist_ok=True)
    result = ScenarioResult(scenario)
    several = len(scenario.methods) > 1
    for method in scenario.methods:
        taps: list[Tap] = []
        if session is not None:
            taps.append(session.tap(method))
        if video is not None:
            vpath = video.with_name(f"{video.stem}_{method}{video.suffix}") if several else video
            taps.append(VideoTap(vpath))
        if viewer:
            taps.append(ViewerTap())

        def on_tick(cell: WipingCell, t: float, taps: list[Tap] = taps) -> None:
            for tap in taps:
                tap.tick(cell, t)

        def on_frame(frame: CameraFrame, taps: list[Tap] = taps) -> None:
            for tap in taps:
                tap.frame(frame)

        with Progress(1.0, f"{scenario.name}/{method}", quiet=quiet) as bar:
            last = [0.0]

            def progress(frac: float, bar: Progress = bar, last: list[float] = last) -> None:
                bar.update(frac - last[0])
                last[0] = frac

            run_result = run_method(
                scenario,
                method,
                name=method,
                progress=progress,
                on_tick=on_tick if taps else None,
                on_frame=on_frame if taps else None,
            )
        result.runs[method] = run_result
        for tap in taps:
            tap.finish(run_result)
    write_outputs(result, out, figures=figures)
    if not quiet:
        print(format_table(result))
        if session is not None:
            print(f"rerun: {session.seconds:.2f} s spent recording")
        print(f"outputs in {out}")
    if session is not None:
        session.wait()  # serve: until Ctrl-C
    for name, r in result.runs.items():
        if r.status != "ok":
            print(f"wiping: run {name!r} diverged: {r.reason}", file=sys.stderr)
    return 0 if result.ok else 1
