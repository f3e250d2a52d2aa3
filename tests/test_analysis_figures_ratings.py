"""The figure of a governed run (wiping.analysis.figures.ratings): drawn for the runs the tempo
governor slowed, and only for those."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wiping import load_scenario
from wiping.analysis.figures import make_figures
from wiping.analysis.figures.ratings import fig_ratings, governed
from wiping.analysis.ratings import ratings_metrics
from wiping.app.experiment import run_method
from wiping.runner import RunResult

from helpers import governed_series


def run_with(scales: list[float]) -> RunResult:
    series = governed_series(scales)
    metrics = ratings_metrics(load_scenario("flat_acquire"), series)
    return RunResult(name="diff", method="diff", series=series, metrics=metrics)


def test_only_slowed_runs_are_governed() -> None:
    runs = {"slow": run_with([1.0, 0.5]), "nominal": run_with([1.0, 1.0])}
    assert list(governed(runs)) == ["slow"]


def test_the_figure_has_the_periods_and_the_last_period_against_phase() -> None:
    fig = fig_ratings({"diff": run_with([1.0, 0.5, 0.8])})
    left, right = fig.axes
    assert left.get_title() == "the period as executed"
    executed, asked = left.lines[:2]
    np.testing.assert_allclose(executed.get_ydata(), [2.0, 4.0, 2.5])
    np.testing.assert_allclose(asked.get_ydata(), [2.0, 2.0, 2.0])
    assert {line.get_label() for line in right.lines} >= {"rating", "margin 0.95"}


def test_make_figures_writes_it_only_for_a_slowed_run(tmp_path: Path) -> None:
    """One period of the cylinder at T = 2 s (the governor slows the iiwa's elbow there) and one
    of the flat cell (it does not)."""
    sets = ["task.periods=1", "orientation.compare=false"]
    cylinder = load_scenario("cylinder_surface", sets)
    make_figures(cylinder, {"diff": run_method(cylinder, "diff")}, tmp_path / "cylinder")
    assert (tmp_path / "cylinder" / "ratings.png").is_file()
    flat = load_scenario("tilted_compare", ["task.periods=1"])
    make_figures(flat, {"diff": run_method(flat, "diff")}, tmp_path / "flat")
    assert (tmp_path / "flat" / "normal_following.png").exists() is False
    assert not (tmp_path / "flat" / "ratings.png").exists()
