"""wiping.analysis.figures.normal on a short real run (steep_tilt, one period, both runs), and the
Rerun
tap's normals for the same kind of run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from wiping import cli
from wiping.analysis.figures import make_figures
from wiping.analysis.figures.normal import fig_normal_following
from wiping.app.experiment import ScenarioResult, load_scenario, run
from wiping.viz import layout


@pytest.fixture(scope="module")
def result() -> ScenarioResult:
    return run(load_scenario("steep_tilt", ["task.periods=1"]))


def test_figure_has_the_three_panels_and_every_run(result: ScenarioResult) -> None:
    fig = fig_normal_following(result.runs)
    axes = fig.get_axes()
    assert len(axes) == 3
    labels = [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert labels == ["diff", "diff_fixed"]


def test_make_figures_writes_it_for_an_estimated_normal(
    result: ScenarioResult, tmp_path: Path
) -> None:
    paths = make_figures(result.scenario, result.runs, tmp_path)
    assert tmp_path / "normal_following.png" in paths
    assert (tmp_path / "normal_following.png").stat().st_size > 10_000


def test_rerun_save_records_the_normals(tmp_path: Path) -> None:
    args = ["run", "steep_tilt", "--set", "task.periods=1", "--set", "orientation.compare=false"]
    code = cli.main([*args, "--rerun", "save", "--out", str(tmp_path), "--quiet", "--no-figures"])
    assert code == 0
    rows: dict[str, int] = {}
    for chunk in RrdReader(tmp_path / "diff.rrd").stream().to_chunks():
        if not chunk.is_static:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    for path in (layout.NORMAL_TOOL_AXIS, layout.NORMAL_ESTIMATED, layout.NORMAL_TRUE):
        assert rows[f"/{path}"] == rows[f"/{layout.CONTACT_FORCE}"]  # one per display frame
    ticks = len(np.load(tmp_path / "diff.npz")["t"])  # the period's 250 Hz ticks
    assert ticks >= 500  # 2 s asked, 2.16 s executed (the governor, while the tool turns)
    for path in (layout.NORMAL_FORCE, layout.TOOL_AXIS_ERROR, layout.NORMAL_ESTIMATE_ERROR):
        assert rows[f"/{path}"] == ticks
