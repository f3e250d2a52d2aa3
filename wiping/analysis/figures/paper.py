"""The figures in the paper's manner (matplotlib, Agg backend).

Each function takes run results (see :class:`wiping.runner.RunResult`) and returns the
``matplotlib.figure.Figure``. The numbering follows the paper: Fig. 1 height and force against
time, Fig. 3 force against x up and down a slope, Fig. 4 the three laws compared, Fig. 5 a
sinusoidal force reference, Figs. 6–7 coaching; with the camera, the tracked markers against
their true positions; :func:`fig_tempo` (not in the paper) the DMP's frequency against the
person's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from wiping.config.scenario import Scenario
    from wiping.runner import RunResult

COLORS = {"velocity_resolved": "tab:red", "direct": "tab:blue", "diff": "tab:green"}


def fig_height_force(run: RunResult) -> Figure:
    """Fig. 1: tool height against the surface, and contact force against its reference."""
    s = run.series
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), constrained_layout=True)
    ax1.plot(s["t"], s["tool_pos"][:, 2] * 1000, label="tool tip z")
    ax1.plot(s["t"], s["target"][:, 2] * 1000, "--", label="DMP target z")
    ax1.plot(s["t"], s["surface_z"] * 1000, ":", color="k", label="surface under the tool")
    ax1.set_ylabel("height (mm)")
    ax1.legend(loc="upper right", fontsize=8)
    ax2.plot(s["t"], s["force_meas"][:, 2], lw=0.6, alpha=0.6, label="measured F (sensor)")
    ax2.plot(s["t"], s["force_true"][:, 2], lw=0.8, label="true F")
    ax2.plot(s["t"], s["force_ref"], "k--", label="F0")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("force (N)")
    ax2.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{run.name}: height and contact force")
    return fig


def fig_force_vs_x(run: RunResult) -> Figure:
    """Fig. 3: force against x in the last period, moving up and down the slope."""
    s = run.series
    last = s["period"] == s["period"].max()
    x, xd, f = s["tool_pos"][last, 0], s["tool_vel"][last, 0], s["force_true"][last, 2]
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    ax.plot(x[xd > 0], f[xd > 0], ".", ms=2, label="moving +x")
    ax.plot(x[xd <= 0], f[xd <= 0], ".", ms=2, label="moving −x")
    ax.axhline(float(np.median(s["force_ref"])), color="k", ls="--", label="F0")
    h = run.metrics.get("hysteresis")
    title = f"{run.name}: force vs x, last period"
    ax.set_title(title if h is None else f"{title} (hysteresis {h:.2f} N)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("force (N)")
    ax.legend(fontsize=8)
    return fig


def fig_compare(runs: Mapping[str, RunResult]) -> Figure:
    """Fig. 4: each law's path against the surface (last period) and its RMS error per period.

    Left: the commanded depth below the surface, surface z − DMP target z, against x: the
    DMP target lies below the table by about F0 (1/k_env + 1/K_z) (sponge and impedance
    springs in series), so a law that has learned the slope keeps it constant.
    """
    from matplotlib.ticker import MaxNLocator

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    styles = {"velocity_resolved": ("-", 2.2), "direct": ("-", 1.4), "diff": ("--", 1.2)}
    for name, run in runs.items():
        s = run.series
        c = COLORS.get(run.method)
        ls, lw = styles.get(run.method, ("-", 1.0))
        last = s["period"] == s["period"].max()
        x = s["tool_pos"][last, 0]
        depth = (s["surface_z"][last] - s["target"][last, 2]) * 1000
        ax1.plot(x, depth, ls, lw=lw, color=c, label=name)
        rms = run.metrics["force_rms_per_period"]
        ax2.semilogy(np.arange(1, len(rms) + 1), np.maximum(rms, 1e-3), color=c, label=name)
    ax1.set_xlabel("x (m)")
    ax1.set_ylabel("surface z − DMP target z (mm)")
    ax1.set_title("commanded depth below the surface, last period")
    ax1.legend(fontsize=8)
    ax2.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax2.set_xlabel("period")
    ax2.set_ylabel("force RMS error (N)")
    ax2.set_title("force error per period")
    ax2.legend(fontsize=8)
    return fig


def fig_force_reference(run: RunResult) -> Figure:
    """Fig. 5: force against its (sinusoidal) reference, and the error signal."""
    s = run.series
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), constrained_layout=True)
    ax1.plot(s["t"], s["force_true"][:, 2], lw=0.8, label="F")
    ax1.plot(s["t"], s["force_ref"], "k--", lw=0.8, label="F0(φ)")
    ax1.set_ylabel("force (N)")
    ax1.legend(fontsize=8)
    ax2.plot(s["t"], s["signal"], lw=0.6)
    ax2.set_ylabel("F0 − F (N)")
    ax2.set_xlabel("time (s)")
    fig.suptitle(f"{run.name}: force tracking of a sinusoidal reference")
    return fig


def fig_coaching_path(run: RunResult) -> Figure:
    """Fig. 6: x–y path of the DMP before, during and after coaching."""
    s = run.series
    coached = run.coached_periods
    fig, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
    if coached:
        groups = [
            ("before", s["period"] == coached[0] - 1, "tab:gray"),
            ("during", np.isin(s["period"], coached), "tab:orange"),
            ("after", s["period"] == s["period"].max(), "tab:blue"),
        ]
        for label, sel, c in groups:
            ax.plot(s["target"][sel, 0], s["target"][sel, 1], color=c, lw=1, label=label)
    else:  # no tutor (e.g. a person at the viewer): the whole path
        ax.plot(s["target"][:, 0], s["target"][:, 1], lw=1, label="path")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.axis("equal")
    ax.legend(fontsize=8)
    ax.set_title(f"{run.name}: path before, during and after coaching")
    return fig


def fig_coaching_time(run: RunResult) -> Figure:
    """Fig. 7: x (or y, where the tutor pushes along y) of the DMP and the tutor's force against
    time."""
    s = run.series
    push = np.abs(s["push_force"]).max(axis=0) if s["push_force"].size else np.zeros(3)
    i = 1 if push[1] > push[0] else 0
    ax_name = "xy"[i]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), constrained_layout=True)
    ax1.plot(s["t"], s["target"][:, i], lw=0.8, label=f"DMP {ax_name}")
    ax1.plot(s["t"], s["tool_pos"][:, i], lw=0.6, alpha=0.7, label=f"tool {ax_name}")
    ax1.set_ylabel(f"{ax_name} (m)")
    ax1.legend(fontsize=8)
    ax2.plot(
        s["t"], s["force_meas"][:, i], lw=0.6, color="tab:orange", label=f"measured force {ax_name}"
    )
    ax2.plot(s["t"], s["push_force"][:, i], "k--", lw=0.8, label=f"tutor force {ax_name}")
    ax2.set_ylabel("force (N)")
    ax2.set_xlabel("time (s)")
    ax2.legend(fontsize=8)
    return fig


def fig_marker_tracking(run: RunResult) -> Figure:
    """The markers as the camera's tracker found them (dots, one per frame) against their true
    centres (lines), per coordinate, and the detection error of the visible frames."""
    s = run.series
    t, truth, found = s["camera_t"], s["camera_truth"], s["camera_detected"]
    visible = s["camera_visible"].astype(bool)
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(8, 8), constrained_layout=True)
    colors = ("tab:red", "tab:blue")
    for k in range(truth.shape[1]):
        c = colors[k % 2]
        for j, ax in enumerate(axes[:3]):
            true_k = np.where(visible[:, k] | np.isfinite(found[:, k, 0]), truth[:, k, j], np.nan)
            ax.plot(t, true_k * 100, color=c, lw=1.0, alpha=0.5)
            ax.plot(t, found[:, k, j] * 100, ".", color=c, ms=2.5, label=f"marker{k + 1}")
        err = np.linalg.norm(found[:, k] - truth[:, k], axis=1) * 1000
        axes[3].plot(t, np.where(visible[:, k], err, np.nan), ".", color=c, ms=2.5)
        hidden = ~visible[:, k] & np.isfinite(truth[:, k, 0]) & (truth[:, k, 2] < 1.0)
        axes[3].plot(t[hidden], np.zeros(int(hidden.sum())), "|", color=c, ms=6, alpha=0.4)
    for ax, name in zip(axes[:3], "xyz", strict=False):
        ax.set_ylabel(f"{name} (cm)")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[3].set_ylabel("error (mm)")
    axes[3].set_xlabel("time (s)")
    m = run.metrics.get("marker_detection_error_m") or {}
    rate = run.metrics.get("marker_detection_rate")
    if m and rate is not None:
        axes[3].set_title(
            f"visible frames: error mean {m['mean'] * 1000:.2f} mm, max {m['max'] * 1000:.2f} mm, "
            f"detected {rate:.0%}; ticks at 0: hidden (parked markers not shown)",
            fontsize=8,
        )
    fig.suptitle(f"{run.name}: markers seen by the camera (dots) and true (lines)")
    return fig


def fig_tempo(run: RunResult, scenario: Scenario) -> Figure:
    """Ω̂ against the person's frequency over time, and the relative error.

    Top: the DMP's Ω (the oscillator's estimate, or the constant Ω) and the person's
    frequency, in Hz, with the demonstration and the lead shaded. Bottom: 100 |Ω̂ − Ω| / Ω (%)
    on a log scale, with the 1 % and 2 % lock thresholds of the metrics.
    """
    from wiping.analysis.metrics import OMEGA_DEMO_PCT, OMEGA_LEAD_PCT, omega_error_pct

    s = run.series
    t, period = s["t"], s["period"]
    two_pi = 2.0 * np.pi
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 5.5), constrained_layout=True)
    spans = [("demonstration", period <= 0, "tab:gray")]
    tempo = scenario.tempo
    if tempo.leads:
        lead = (period >= tempo.lead_first_period) & (period <= tempo.last_lead_period)
        spans.append(("person leads", lead, "tab:orange"))
    for label, sel, color in spans:
        if np.any(sel):
            for ax in (ax1, ax2):
                ax.axvspan(t[sel][0], t[sel][-1], color=color, alpha=0.12, lw=0)
            ax1.text(
                t[sel][0],
                1.0,
                f" {label}",
                transform=ax1.get_xaxis_transform(),
                va="top",
                fontsize=8,
            )
    ax1.plot(t, s["omega_true"] / two_pi, "k--", lw=1.0, label="person's frequency")
    ax1.plot(t, s["omega"] / two_pi, color="tab:blue", lw=1.0, label="DMP's Ω̂")
    ax1.set_ylabel("frequency (Hz)")
    ax1.legend(loc="lower right", fontsize=8)
    err = np.maximum(omega_error_pct(s["omega"], s["omega_true"]), 1e-4)
    ax2.semilogy(t, err, color="tab:blue", lw=0.8)
    for pct in (OMEGA_DEMO_PCT, OMEGA_LEAD_PCT):
        ax2.axhline(pct, color="k", ls=":", lw=0.8)
        ax2.text(t[-1], pct, f"{pct:g} %", va="bottom", ha="right", fontsize=7)
    ax2.set_ylabel("|Ω̂ − Ω| / Ω (%)")
    ax2.set_xlabel("time (s)")
    told = scenario.task.period_s
    shown = tempo.demo_period_s or told
    title = f"{run.name}: phase source {scenario.dmp.phase_source!r}, told T = {told:g} s, "
    title += f"demonstrated at {shown:g} s"
    if tempo.lead_period_s is not None:
        title += f", led at {tempo.lead_period_s:g} s"
    fig.suptitle(title, fontsize=10)
    return fig
