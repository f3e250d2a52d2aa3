"""The figure of a governed run (matplotlib, Agg backend).

:func:`fig_ratings` shows, for every run of a scenario that the tempo governor slowed
(:mod:`wiping.control.governor`), the period as executed against the one asked, per adaptation
period; and, over the last period, the phase-rate scale s and the arm's fastest joint against its
rating, both against the phase, with the governor's margin and the rating drawn in.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from wiping.analysis.ratings import SLOWED

if TYPE_CHECKING:
    from wiping.runner import RunResult


def governed(runs: Mapping[str, RunResult]) -> dict[str, RunResult]:
    """The runs the governor slowed (by more than 0.5 % over the run)."""
    return {n: r for n, r in runs.items() if r.metrics.get("governor_slowdown", 0.0) > SLOWED}


def fig_ratings(runs: Mapping[str, RunResult], margin: float = 0.95) -> Figure:
    """Executed and asked period per period; s and the joint speed ratio over the last period."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    for name, run in runs.items():
        m, s = run.metrics, run.series
        eff = m.get("effective_period_s_per_period", [])
        k = np.arange(1, len(eff) + 1)
        (line,) = ax1.plot(k, eff, "o-", ms=3, label=f"{name}: executed")
        ax1.plot(k, m.get("nominal_period_s_per_period", []), "--", color=line.get_color(),
                 label=f"{name}: asked")  # fmt: skip
        last = np.flatnonzero(s["period"] == s["period"].max())
        last = last[np.argsort(s["phase"][last], kind="stable")]  # a wrap's tick in its place
        phase = s["phase"][last]
        ax2.plot(phase, s["phase_rate_scale"][last], color=line.get_color(), label=f"{name}: s")
        ax2.plot(phase, s["joint_speed_ratio"][last], ":", color=line.get_color(),
                 label=f"{name}: fastest joint / rating")  # fmt: skip
    ax2.axhline(1.0, color="k", lw=0.8, label="rating")
    ax2.axhline(margin, color="k", lw=0.8, ls="--", label=f"margin {margin:g}")
    ax1.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax1.set_xlabel("period")
    ax1.set_ylabel("period (s)")
    ax1.set_title("the period as executed")
    ax2.set_xlabel("phase φ (rad), last period")
    ax2.set_ylabel("share")
    ax2.set_title("phase-rate scale and joint speed")
    for ax in (ax1, ax2):
        ax.legend(fontsize=7)
    return fig
