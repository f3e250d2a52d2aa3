"""The figure of area wiping (``coverage`` section): the dirt map before and after, with the path.

One row per run: the dirt at the start with the target region (the dashed outline) and the
nominal pattern, after the first adaptation period, and at the end with the pad's contact path
(the ticks with the normal force at least ``coverage.min_force_n``, where the law wipes); below,
the clean share of the target (dirt < 0.1) against the run time, the 95 % line dotted.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import pyplot as plt
from matplotlib.figure import Figure

from wiping.analysis.coverage import COVERAGE_GOAL
from wiping.scene.dirt import CLEAN_LEVEL, contact_data

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from wiping.config.scenario import Scenario
    from wiping.runner import RunResult

COLORS = {"velocity_resolved": "tab:red", "direct": "tab:blue", "diff": "tab:green"}


def _map(ax: Axes, s: dict[str, np.ndarray], dirt: np.ndarray, title: str) -> None:
    x, y = s["dirt_x"], s["dirt_y"]
    c = x[1] - x[0] if x.size > 1 else 0.005
    extent = (x[0] - c / 2, x[-1] + c / 2, y[0] - c / 2, y[-1] + c / 2)
    ax.imshow(dirt, origin="lower", extent=extent, cmap="YlOrBr", vmin=0.0, vmax=1.0)
    ax.contour(
        x,
        y,
        s["dirt_target"].astype(float),
        levels=[0.5],
        colors="k",
        linewidths=0.8,
        linestyles="--",
    )
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)


def fig_dirt_maps(scenario: Scenario, runs: Mapping[str, RunResult]) -> Figure:
    """The dirt maps of every run with a dirt layer and their coverage over time."""
    from wiping.person.patterns import pattern_path
    from wiping.runner.assembly import make_demonstration

    assert scenario.coverage is not None
    path = pattern_path(make_demonstration(scenario))
    items = [(k, r) for k, r in runs.items() if "dirt_final" in r.series]
    fig = plt.figure(figsize=(10, 2.6 * len(items) + 2.2), constrained_layout=True)
    grid = fig.add_gridspec(len(items) + 1, 3, height_ratios=[1.0] * len(items) + [0.8])
    for row, (name, run) in enumerate(items):
        s = run.series
        ax0, ax1, ax2 = (fig.add_subplot(grid[row, c]) for c in range(3))
        _map(ax0, s, np.ones_like(s["dirt_final"]), f"{name}: start, nominal path")
        ax0.plot(path[:, 0], path[:, 1], color="tab:blue", lw=0.6)
        first = s["dirt_maps"][0] if s["dirt_maps"].shape[0] else s["dirt_final"]
        _map(ax1, s, first, "after period 1")
        cov = run.metrics.get("coverage_final")
        _map(ax2, s, s["dirt_final"], f"end: coverage {cov:.1%} (dirt < {CLEAN_LEVEL:g})")
        contact, fn = contact_data(scenario.surface, s["pad_center"], s["force_true"])
        wiping = fn >= scenario.coverage.min_force_n
        ax2.plot(contact[wiping, 0], contact[wiping, 1], ",", color="tab:blue", alpha=0.3)
        for ax in (ax0, ax1, ax2):
            ax.set_xlabel("x (m)", fontsize=8)
        ax0.set_ylabel("y (m)", fontsize=8)
    ax = fig.add_subplot(grid[len(items), :])
    for name, run in items:
        s = run.series
        ax.plot(s["t"], s["coverage"], color=COLORS.get(run.method), lw=1.2, label=name)
    ax.axhline(COVERAGE_GOAL, color="k", ls=":", lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("clean share of the target")
    ax.set_ylim(0.0, 1.02)
    ax.legend(fontsize=8)
    fig.suptitle(f"{scenario.name}: dirt left on the table (1 = untouched)", fontsize=10)
    return fig
