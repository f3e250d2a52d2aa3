"""Figures of a finished run (matplotlib, Agg backend, PNG files written atomically).

:func:`make_figures` picks those that fit a scenario and saves them: the paper's
(:mod:`~wiping.analysis.figures.paper`), with an estimated surface normal
:func:`~wiping.analysis.figures.normal.fig_normal_following`, with a dirt layer (``coverage``)
the dirt maps, :func:`~wiping.analysis.figures.coverage.fig_dirt_maps`, with the flat pad
(``tool.pad = "flat"``) its contact, :func:`~wiping.analysis.figures.patch.fig_contact_patch`,
and where the tempo governor slowed a run :func:`~wiping.analysis.figures.ratings.fig_ratings`
(``ratings.png``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from wiping.analysis.figures.coverage import fig_dirt_maps
from wiping.analysis.figures.normal import fig_normal_following
from wiping.analysis.figures.paper import (
    COLORS,
    fig_coaching_path,
    fig_coaching_time,
    fig_compare,
    fig_force_reference,
    fig_force_vs_x,
    fig_height_force,
    fig_marker_tracking,
    fig_tempo,
)
from wiping.analysis.figures.patch import fig_contact_patch
from wiping.analysis.figures.ratings import fig_ratings, governed
from wiping.util.atomic import atomic_path

if TYPE_CHECKING:
    from wiping.config.scenario import Scenario
    from wiping.runner import RunResult


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` atomically and close it."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def make_figures(scenario: Scenario, runs: Mapping[str, RunResult], out_dir: Path) -> list[Path]:
    """Save the figures that fit ``scenario`` into ``out_dir``; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, run in runs.items():
        if run.series["t"].size < 2:
            continue
        paths.append(save(fig_height_force(run), out_dir / f"{name}_height_force.png"))
        if scenario.surface.kind == "tilted":
            paths.append(save(fig_force_vs_x(run), out_dir / f"{name}_force_vs_x.png"))
        if scenario.force.profile == "sinusoidal":
            paths.append(save(fig_force_reference(run), out_dir / f"{name}_force_reference.png"))
        if scenario.coaching.mode != "none":
            paths.append(save(fig_coaching_path(run), out_dir / f"{name}_coaching_path.png"))
            paths.append(save(fig_coaching_time(run), out_dir / f"{name}_coaching_time.png"))
        if "camera_t" in run.series and run.series["camera_t"].size > 1:
            paths.append(save(fig_marker_tracking(run), out_dir / f"{name}_marker_tracking.png"))
        if scenario.tempo.active or scenario.dmp.phase_source == "afo":
            paths.append(save(fig_tempo(run, scenario), out_dir / f"{name}_tempo.png"))
    ok = {
        k: r
        for k, r in runs.items()
        if r.series["t"].size > 1 and r.metrics["force_rms_per_period"]
    }
    if len(ok) > 1:
        paths.append(save(fig_compare(ok), out_dir / "compare.png"))
    dirty = {k: r for k, r in runs.items() if "dirt_final" in r.series and r.series["t"].size > 1}
    if dirty and scenario.coverage is not None:  # area wiping (wiping.analysis.figures.coverage)
        paths.append(save(fig_dirt_maps(scenario, dirty), out_dir / "dirt_maps.png"))
    if ok and scenario.orientation.estimated:
        path = out_dir / "normal_following.png"
        paths.append(save(fig_normal_following(ok), path))
    flat = {k: r for k, r in ok.items() if "patch_forces" in r.series}
    if flat:  # the flat pad (wiping.analysis.figures.patch)
        paths.append(save(fig_contact_patch(flat), out_dir / "contact_patch.png"))
    slowed = governed(ok)
    if slowed:  # the tempo governor stretched a run (wiping.analysis.figures.ratings)
        margin = scenario.control.speed_margin
        paths.append(save(fig_ratings(slowed, margin), out_dir / "ratings.png"))
    return paths


__all__ = [
    "COLORS",
    "fig_coaching_path",
    "fig_coaching_time",
    "fig_compare",
    "fig_contact_patch",
    "fig_dirt_maps",
    "fig_force_reference",
    "fig_force_vs_x",
    "fig_height_force",
    "fig_marker_tracking",
    "fig_normal_following",
    "fig_ratings",
    "fig_tempo",
    "make_figures",
    "save",
]
