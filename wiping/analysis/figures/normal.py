"""The figure of surface-normal following (matplotlib, Agg backend).

:func:`fig_normal_following` compares the runs of a scenario with an estimated normal (usually
one with the tool following the learned normal and one with it pointing down,
``orientation.compare``): per adaptation period the RMS of the normal force against F0 and the
RMS angles of the tool axis and of the estimate to the true normal, and, over the last period,
the angles in the stroke's plane against x.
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

if TYPE_CHECKING:
    from wiping.runner import RunResult

FIXED_COLOR = "tab:gray"
FOLLOW_COLOR = "tab:green"


def _pitch_deg(n: np.ndarray) -> np.ndarray:
    """The angle of unit vectors from z in the x–z plane, deg (positive toward +x)."""
    ret: np.ndarray = np.degrees(np.arctan2(n[:, 0], n[:, 2]))
    return ret


def _color(name: str) -> str:
    return FIXED_COLOR if name.endswith("_fixed") else FOLLOW_COLOR


def fig_normal_following(runs: Mapping[str, RunResult]) -> Figure:
    """Normal force and angles per period, and the angles against x in the last period."""
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(15, 4.2), constrained_layout=True)
    shown_true = False
    for name, run in runs.items():
        m, s, c = run.metrics, run.series, _color(name)
        rms = m.get("normal_force_rms_per_period", [])
        k = np.arange(1, len(rms) + 1)
        ax1.semilogy(k, np.maximum(rms, 1e-3), color=c, label=name)
        ax2.plot(
            k, m.get("tool_axis_error_deg_per_period", []), color=c, label=f"{name}: tool axis"
        )
        ax2.plot(
            k,
            m.get("normal_estimate_error_deg_per_period", []),
            "--",
            color=c,
            label=f"{name}: estimate",
        )
        last = s["period"] == s["period"].max()
        x = s["tool_pos"][last, 0]
        if not shown_true:
            ax3.plot(x, _pitch_deg(s["normal_true"][last]), "k.", ms=2, label="true normal")
            shown_true = True
        ax3.plot(x, _pitch_deg(-s["tool_axis"][last]), ".", ms=2, color=c, label=f"{name}: tool")
        ax3.plot(x, _pitch_deg(s["normal_est"][last]), ",", color=c, alpha=0.5, label=f"{name}: n̂")
    for ax in (ax1, ax2):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("period")
    ax1.set_ylabel("RMS of F·n − F0 (N)")
    ax1.set_title("normal force (true normal)")
    ax2.set_ylabel("RMS angle to the true normal (deg)")
    ax2.set_title("tool axis and estimate")
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("angle from vertical in x–z (deg)")
    ax3.set_title("last period")
    for ax in (ax1, ax2, ax3):
        ax.legend(fontsize=7)
    return fig
