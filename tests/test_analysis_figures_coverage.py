"""wiping.analysis.figures.coverage on a short real run (an ellipse with a dirt layer), and the
Rerun
tap's dirt image for the same kind of run."""

from __future__ import annotations

from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from wiping import cli
from wiping.analysis.figures import make_figures
from wiping.analysis.figures.coverage import fig_dirt_maps
from wiping.app.experiment import ScenarioResult, load_scenario, run
from wiping.viz import layout

SETS = [
    "task.pattern=ellipse",
    "task.periods=2",
    "task.start=contact",
    "coverage.cell_m=0.005",
    "methods=['diff', 'velocity_resolved']",
]


@pytest.fixture(scope="module")
def result() -> ScenarioResult:
    return run(load_scenario("flat_acquire", SETS))


def test_figure_has_three_maps_per_run_and_the_coverage(result: ScenarioResult) -> None:
    fig = fig_dirt_maps(result.scenario, result.runs)
    axes = fig.get_axes()
    assert len(axes) == 3 * 2 + 1
    labels = [t.get_text() for t in axes[-1].get_legend().get_texts()]
    assert labels == ["diff", "velocity_resolved"]


def test_make_figures_writes_it_with_a_dirt_layer(result: ScenarioResult, tmp_path: Path) -> None:
    paths = make_figures(result.scenario, result.runs, tmp_path)
    assert tmp_path / "dirt_maps.png" in paths
    assert (tmp_path / "dirt_maps.png").stat().st_size > 10_000


def test_rerun_save_records_the_dirt_on_the_table(tmp_path: Path) -> None:
    args = ["run", "flat_acquire", *[a for s in SETS[:-1] for a in ("--set", s)]]
    code = cli.main([*args, "--rerun", "save", "--out", str(tmp_path), "--quiet", "--no-figures"])
    assert code == 0
    rows: dict[str, int] = {}
    for chunk in RrdReader(tmp_path / "velocity_resolved.rrd").stream().to_chunks():
        if not chunk.is_static:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    # one image per display frame
    assert rows[f"/{layout.DIRT}"] == rows[f"/{layout.CONTACT_FORCE}"]
