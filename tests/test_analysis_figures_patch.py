"""wiping.analysis.figures.patch on a short real run with the flat pad (steep_tilt, one period,
both runs), and the Rerun tap's patch for the same kind of run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wiping import cli
from wiping.analysis.figures import make_figures
from wiping.analysis.figures.patch import (
    PHASES,
    fig_contact_patch,
    footprint_of,
    last_period_ticks,
    pressure_grid,
)
from wiping.app.experiment import ScenarioResult, load_scenario, run
from wiping.scene.dirt import FaceFootprint
from wiping.scene.face import FACE_GRID, element_xy
from wiping.viz import layout

from helpers import rrd_rows

FLAT = ["task.periods=1", "tool.pad=flat"]


@pytest.fixture(scope="module", params=["rectangle", "disc"])
def result(request: pytest.FixtureRequest) -> ScenarioResult:
    return run(load_scenario("steep_tilt", [*FLAT, f"tool.face_shape={request.param}"]))


def test_the_run_records_each_elements_force(result: ScenarioResult) -> None:
    shape = result.scenario.tool.face_shape
    for r in result.runs.values():
        s = r.series
        assert s["patch_forces"].shape == (s["t"].size, len(element_xy(shape)))
        assert footprint_of(r).shape == shape
        on = s["contact_area_fraction"] > 0.0
        total = s["patch_forces"].sum(axis=1)
        assert np.all(total[on] > 0.0)


def test_pressure_grid_puts_each_element_on_the_face() -> None:
    face = FaceFootprint(element_xy())
    forces = np.zeros(len(element_xy()))
    forces[0] = 1.0  # the middle element
    grid = pressure_grid(forces, face)
    assert grid.shape == (FACE_GRID[1], FACE_GRID[0])
    tile = face.areas.sum() / len(forces)
    mid = (FACE_GRID[1] // 2, FACE_GRID[0] // 2)
    assert grid[mid] == pytest.approx(1e-3 / tile) and grid.sum() == grid[mid]
    ticks = last_period_ticks(np.array([0, 1, 1, 2, 2, 2, 2]))
    assert ticks.size == len(PHASES) and np.all(ticks >= 3)


def test_figure_has_a_map_row_per_run_and_make_figures_writes_it_for_the_flat_pad_only(
    result: ScenarioResult, tmp_path: Path
) -> None:
    axes = fig_contact_patch(result.runs).get_axes()
    maps = [ax for ax in axes if ax.get_xlabel() == "face x (mm)"]
    assert all(ax.get_images() or ax.collections for ax in maps)  # tiles, or the disc's dots
    assert len(maps) == len(PHASES) * len(result.runs)
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == list(result.runs)
    written = make_figures(result.scenario, result.runs, tmp_path)
    assert (tmp_path / "contact_patch.png").stat().st_size > 10_000
    assert tmp_path / "contact_patch.png" in written
    for r in result.runs.values():
        r.series.pop("patch_forces")  # as the sphere's runs have it
    sphere = make_figures(result.scenario, result.runs, tmp_path / "sphere")
    assert not any(p.name == "contact_patch.png" for p in sphere)


def test_rerun_save_records_the_patch(tmp_path: Path) -> None:
    args = ["run", "steep_tilt", "--set", "orientation.compare=false"]
    args += [arg for s in FLAT for arg in ("--set", s)]
    code = cli.main([*args, "--rerun", "save", "--out", str(tmp_path), "--quiet", "--no-figures"])
    assert code == 0
    rows = rrd_rows(tmp_path / "diff.rrd")
    assert rows[f"/{layout.PATCH}"] == rows[f"/{layout.CONTACT_FORCE}"]  # one per display frame
