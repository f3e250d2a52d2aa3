"""Acceptance: the paper's experiments reproduced in the MuJoCo cell (iiwa 14, 1 kHz physics,
0.2 N sensor noise, F0 = 6 N, T = 2 s, stroke ±0.12 m unless the scenario says otherwise).

Each scenario runs once per module (real physics, real mink, the bundled TOML with its
default gains); the tests then check the criteria of the issue on the recorded data.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from wiping.analysis import metrics
from wiping.app.experiment import ScenarioResult, load_scenario, run, run_method
from wiping.cell import WipingCell
from wiping.config.scenario import CoachingSection
from wiping.envelope.claims import CLAIMS, Outcome
from wiping.scene import panda
from wiping.scene.face import element_count, element_names

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@cache
def result_with(name: str, *sets: str) -> ScenarioResult:
    """A bundled scenario's run with ``sets``, once per module."""
    return run(load_scenario(SCENARIOS / f"{name}.toml", list(sets)))


def result(name: str) -> ScenarioResult:
    return result_with(name)


def rms(name: str, method: str) -> list[float]:
    r = result(name).runs[method]
    assert r.status == "ok", r.reason
    return list(r.metrics["force_rms_per_period"])


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


# --- flat_acquire (Figs. 1-2) -----------------------------------------------------------------


def test_flat_acquire_finds_contact_within_two_periods() -> None:
    r = result("flat_acquire").runs["velocity_resolved"]
    s = r.series
    adapt = s["period"] >= 1
    touching = s["force_true"][adapt, 2] > 0.05
    assert touching.any()
    first_period = int(s["period"][adapt][np.argmax(touching)])
    assert first_period <= 2


def test_flat_acquire_holds_6n_from_period_5() -> None:
    r = result("flat_acquire").runs["velocity_resolved"]
    s = r.series
    fz = s["force_true"][:, 2]
    k_max = int(s["period"].max())
    assert k_max >= 10
    for k in range(5, k_max + 1):
        sel = s["period"] == k
        assert abs(fz[sel].mean() - 6.0) < 0.5, (k, fz[sel].mean())
    assert max(rms("flat_acquire", "velocity_resolved")[4:]) < 1.0


# --- tilted_compare (Fig. 4) and hysteresis (Fig. 3) ------------------------------------------


def test_tilted_compare_diff_beats_both_at_period_20() -> None:
    vr, di, df = (rms("tilted_compare", m) for m in ("velocity_resolved", "direct", "diff"))
    assert df[19] < di[19]
    assert df[19] < vr[19]
    assert df[19] < 0.5


def test_tilted_compare_learned_laws_end_below_feedback() -> None:
    vr, di = rms("tilted_compare", "velocity_resolved"), rms("tilted_compare", "direct")
    assert len(di) == 60
    assert di[59] < vr[59]


def test_tilted_compare_direct_learns_and_diff_is_faster() -> None:
    di, df = rms("tilted_compare", "direct"), rms("tilted_compare", "diff")
    assert di[19] < 0.5 * di[0]
    assert df[9] < 0.5 * di[9]


@pytest.mark.parametrize("method", ["velocity_resolved", "direct", "diff"])
def test_tilted_compare_no_law_grows(method: str) -> None:
    r = rms("tilted_compare", method)
    assert r[59] <= r[19] + 0.2


@pytest.mark.parametrize("name", ["tilted_compare", "flat_acquire"])
def test_the_papers_cells_keep_their_period(name: str) -> None:
    """The tempo governor barely touches the paper's cells: every period of every law as executed
    within 2 % of T = 2 s (``flat_acquire``, whose iiwa elbow is at 0.97 of its rating
    ungoverned, 0.4 % longer on average; ``tilted_compare`` not at all)."""
    for run_name, r in result(name).runs.items():
        for k, period in enumerate(r.metrics["effective_period_s_per_period"], start=1):
            assert period == pytest.approx(2.0, rel=0.02), (run_name, k)


def test_tilted_hysteresis_ordering() -> None:
    runs = result("tilted_compare").runs
    h = {m: runs[m].metrics["hysteresis"] for m in runs}
    assert h["diff"] <= h["direct"] < h["velocity_resolved"]
    assert h["velocity_resolved"] > 1.0


# --- the same claims at other stroke periods and task rates ------------------------------------
# The gains are per period (docs/method.md, section 9), so the defaults must hold the Fig. 4
# claims at T = 1.5, 2, 3 s and at task rates of 250 and 500 Hz (physics stays at 1 kHz). The
# claims are those of the tests above (wiping.envelope.claims, one function per test).

PERIODS_S = (1.5, 2.0, 3.0)
TASK_HZ = (250.0, 500.0)


@cache
def tilted(period_s: float, task_hz: float) -> Outcome:
    if (period_s, task_hz) == (2.0, 250.0):
        res = result("tilted_compare")
    else:
        sets = [f"task.period_s={period_s}", f"control.task_hz={task_hz}"]
        res = run(load_scenario(SCENARIOS / "tilted_compare.toml", sets))
    runs = {
        m: {
            "status": r.status,
            "reason": r.reason,
            "rms": r.metrics["force_rms_per_period"],
            "hysteresis": r.metrics["hysteresis"],
        }
        for m, r in res.runs.items()
    }
    return Outcome(runs, res.scenario.task.periods)


KNOWN: dict[tuple[float, float, str], str] = {}
"""Cells expected to fail, with the measured reason: none. (At T = 1.5 s the pad used to pop off
the table for single samples every period with the contact's dmin 0.1; with dmin 0.05 and the
laws starting at P = p̄ every claim holds at every period and task rate.)"""


def _cells() -> list[object]:
    out: list[object] = []
    for period_s in PERIODS_S:
        for task_hz in TASK_HZ:
            for claim in CLAIMS:
                reason = KNOWN.get((period_s, task_hz, claim))
                marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
                out.append(pytest.param(period_s, task_hz, claim, marks=marks))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("period_s", "task_hz", "claim"), _cells())
def test_tilted_compare_claims_hold_across_period_and_task_rate(
    period_s: float, task_hz: float, claim: str
) -> None:
    verdict = CLAIMS[claim](tilted(period_s, task_hz))
    assert verdict.holds, verdict.reason


def test_tilted_velocity_resolved_shows_hysteresis() -> None:
    r = result("tilted_velocity_resolved").runs["velocity_resolved"]
    assert r.status == "ok"
    assert r.metrics["hysteresis"] > 1.0


# --- sinusoidal force reference (Fig. 5) ------------------------------------------------------


def test_sinusoidal_force_reference_is_tracked_by_period_20() -> None:
    assert rms("sinusoidal_force", "direct")[19] < 0.5


# --- coaching (Figs. 6-7) ---------------------------------------------------------------------


def test_coaching_force_changes_path_near_pushed_phase_only() -> None:
    res = result("coaching_force")
    r = res.runs["diff"]
    assert r.status == "ok", r.reason
    m = r.metrics
    pushed = res.scenario.coaching.pushes[0].phase_rad
    assert m["path_change_m"] >= 0.03
    lag = wrap(m["path_change_phase_rad"] - pushed)
    assert 0.0 <= lag <= 0.6, lag
    assert m["path_change_share_outside"] <= 0.10


def test_coaching_force_path_stays_and_contact_force_is_kept() -> None:
    m = result("coaching_force").runs["diff"].metrics
    assert m["drift_per_period_m"] < 1e-3
    assert m["coaching_force_z_min_n"] >= 4.5
    assert m["coaching_force_z_max_n"] <= 7.5


def test_coaching_force_learned_change_is_smooth() -> None:
    """After the pushes the peak lateral force at the sensor per period stays within 1 N of the
    pre-coaching peak (friction and the tool's inertia): the learned change asks the arm for no
    more than it can follow (without the error footprint it saturated the elbow: 4.4 N)."""
    m = result("coaching_force").runs["diff"].metrics
    before, after = m["lateral_force_peak_before_n"], m["lateral_force_peak_after_n"]
    assert 1.5 < before < 3.0
    assert after <= before + 1.0, (before, after)


def test_friction_alone_does_not_coach() -> None:
    base = load_scenario(SCENARIOS / "coaching_force.toml")
    sc = dataclasses.replace(
        base,
        coaching=CoachingSection(mode="force", pushes=[]),
        task=dataclasses.replace(base.task, periods=20),
    )
    assert sc.tool.friction == pytest.approx(0.3)
    r = run(sc).runs["diff"]
    assert r.status == "ok", r.reason
    s = r.series
    x = s["target"][:, 0]
    first = metrics.path_by_phase(s["phase"][s["period"] == 1], x[s["period"] == 1])
    assert np.all(np.isfinite(first))
    last = metrics.path_by_phase(s["phase"][s["period"] == 20], x[s["period"] == 20])
    assert float(np.nanmax(np.abs(last - first))) < 1e-3


def test_coaching_gesture_moves_path_away_from_marker_near_its_phase() -> None:
    res = result("coaching_gesture")
    r = res.runs["diff"]
    assert r.status == "ok", r.reason
    m = r.metrics
    s = r.series
    held = np.isin(s["period"], r.coached_periods)
    dist = s["marker_dist"][held]
    assert dist.min() == pytest.approx(0.05, abs=0.006)  # the hand is held 5 cm from the path
    closest_phase = float(s["phase"][held][np.argmin(dist)])
    # the marker is beyond the +x end of the stroke: the path must retreat (negative change)
    assert m["path_change_signed_m"] < -0.005
    assert abs(wrap(m["path_change_phase_rad"] - closest_phase)) <= 0.6
    assert m["path_change_share_outside"] <= 0.10
    assert m["drift_per_period_m"] < 1e-3


def test_coaching_gesture_sees_the_markers_through_the_camera() -> None:
    """Eq. (19) from the tracked markers (the scenario's default perception): detection error
    over the frames in which a marker is visible, mean ≤ 5 mm and max ≤ 15 mm, detected in ≥ 90 %
    of them; the arm does hide the markers in some frames."""
    res = result("coaching_gesture")
    assert res.scenario.coaching.perception == "camera"
    m = res.runs["diff"].metrics
    err = m["marker_detection_error_m"]
    assert err["mean"] <= 0.005, err
    assert err["max"] <= 0.015, err
    assert m["marker_detection_rate"] >= 0.90
    frames_held = 4 * 2 * 30 * 2  # 4 periods of 2 s at 30 Hz, both markers
    assert 0.6 * frames_held < m["marker_visible_frames"] < frames_held  # some are hidden


def test_coaching_gesture_tracker_bridges_the_arm_and_drops_the_withdrawn_hand() -> None:
    """While the hand is held the law always has both markers (the tracker holds them through
    the frames in which the arm hides them); once the hand is withdrawn they are dropped within
    the hold time plus a frame and the latency."""
    res = result("coaching_gesture")
    r = res.runs["diff"]
    s = r.series
    c, hold = res.scenario.coaching, res.scenario.coaching.tracker.hold_s
    t0 = float(s["t"][np.argmax(s["period"] == r.coached_periods[0])])
    t1 = float(s["t"][np.argmax(s["period"] == r.coached_periods[-1] + 1)])  # withdrawn
    frame = 1.0 / c.camera.rate_hz
    late = c.camera.latency_s + frame + 0.004
    seen = s["markers_seen"] > 0.5
    held = (s["t"] >= t0 + late) & (s["t"] < t1)
    assert seen[held].all()
    assert not seen[s["t"] < t0].any()
    gone = s["t"] >= t1 + hold + late
    assert not seen[gone].any()
    assert seen[(s["t"] >= t1) & (s["t"] < t1 + hold)].all()  # held, not yet dropped


def test_coaching_gesture_records_what_the_camera_cost() -> None:
    """The camera's share of the run's wall time is a benchmark figure (``wiping bench --only
    perception``, ``docs/performance.md``): it depends on the machine's load, so it is not
    asserted here; the run reports it, and it is a part of the run."""
    r = result("coaching_gesture").runs["diff"]
    assert 0.0 < r.camera_seconds < r.wall_seconds


def test_coaching_gesture_with_the_oracle_still_runs() -> None:
    """The tutor's scripted positions instead of the camera: no rendering, same criteria."""
    res = run(load_scenario(SCENARIOS / "coaching_gesture.toml", ["coaching.perception=oracle"]))
    r = res.runs["diff"]
    assert r.status == "ok", r.reason
    assert "camera_t" not in r.series and r.camera_seconds == 0.0
    assert r.metrics["path_change_signed_m"] < -0.005
    assert r.metrics["path_change_share_outside"] <= 0.10


def test_coaching_obstacle_moves_the_middle_of_the_stroke_sideways() -> None:
    """Pushes in −y at φ = π (the middle of the stroke, moving −x) reshape y there: ≥ 3 cm,
    ≤ 10 % of the change more than 0.8 rad away, no drift; x keeps its path; z force 6 ± 1.5 N
    while coaching (the metric of ``coaching_force``); the lateral peak as in item 5."""
    res = result("coaching_obstacle")
    r = res.runs["diff"]
    assert r.status == "ok", r.reason
    m = r.metrics
    pushed = res.scenario.coaching.pushes[0].phase_rad
    assert m["path_change_y_m"] >= 0.03
    assert m["path_change_y_signed_m"] < 0.0  # the way it was pushed
    assert 0.0 <= wrap(m["path_change_y_phase_rad"] - pushed) <= 0.6
    assert m["path_change_y_share_outside"] <= 0.10
    assert m["drift_y_per_period_m"] < 1e-3
    assert m["path_change_m"] < 1e-3  # x is not coached by sideways pushes
    assert m["coaching_force_z_min_n"] >= 4.5
    assert m["coaching_force_z_max_n"] <= 7.5
    assert m["lateral_force_peak_after_n"] <= m["lateral_force_peak_before_n"] + 1.0


def test_coaching_obstacle_keeps_6n_from_the_second_period_to_the_end() -> None:
    """z force 6 ± 1.5 N in every sample from the second period to the end (the first ticks after
    the warm-up are the start transient of every batch-started scenario)."""
    s = result("coaching_obstacle").runs["diff"].series
    fz = s["force_true"][s["period"] >= 2, 2]
    assert fz.min() >= 4.5 and fz.max() <= 7.5, (fz.min(), fz.max())


# --- sinusoidal surface -----------------------------------------------------------------------


def test_sinusoidal_surface_diff() -> None:
    assert rms("sinusoidal_surface", "diff")[19] < 1.0


# --- area wiping: the dirt a 2-D pattern wipes off (wiping.person.patterns, wiping.analysis.coverag


def coverage(name: str, method: str) -> dict:
    r = result(name).runs[method]
    assert r.status == "ok", r.reason
    return r.metrics


def test_area_lissajous_diff_cleans_the_rectangle_and_holds_the_force() -> None:
    m = coverage("area_lissajous", "diff")
    assert m["coverage_cells"] == 48 * 32  # 0.24 x 0.16 m in 5 mm cells
    assert m["coverage_final"] >= 0.98
    assert m["force_rms_per_period"][19] < 0.5
    assert m["time_to_95pct_s"] is not None
    per = m["coverage_per_period"]
    assert len(per) == 20 and np.all(np.diff(per) >= 0.0)


def test_area_lissajous_dirt_maps_are_per_period() -> None:
    """The update's cost is a benchmark figure (``wiping bench --only coverage``), not a test."""
    r = result("area_lissajous").runs["diff"]
    s = r.series
    assert s["dirt_maps"].shape == (20, *s["dirt_final"].shape)
    assert s["coverage"].shape == s["t"].shape
    assert np.all(np.diff(s["coverage"]) >= 0.0)  # dirt never grows back
    np.testing.assert_array_equal(s["dirt_maps"][-1], s["dirt_final"])  # the run ends a period


def test_area_wavy_diff_covers_more_than_velocity_resolved() -> None:
    """Where velocity-resolved bears on less of the face on the 10 mm waves the dirt stays
    (measured: coverage 100 % against 92.0 %, the face's contact area 0.64 against 0.61 in the
    last period; the sphere, one point, kept contact 100 % against 84.5 %)."""
    diff, vr = coverage("area_wavy", "diff"), coverage("area_wavy", "velocity_resolved")
    assert diff["coverage_final"] > vr["coverage_final"]
    assert diff["dirt_remaining"] < vr["dirt_remaining"]
    area = "contact_area_fraction_last_period"
    assert diff[area] > vr[area]


# --- tempo_follow: the person's tempo (docs/method.md, section 11) ------------------------------


def tempo_run(name: str = "tempo_follow", sets: tuple[str, ...] = ()) -> dict:
    r = result_with(name, *sets).runs["diff"]
    assert r.status == "ok", r.reason
    return r.metrics


def tempo_metrics() -> dict:
    """The scenario's own run (an oscillator)."""
    return tempo_run()


def test_tempo_follow_finds_the_demonstrated_frequency_within_5_periods() -> None:
    """Told 2 s, shown 2.4 s: Ω̂ within 1 % for good within 5 demonstrated periods, and it keeps
    that estimate until the person changes tempo."""
    sc = load_scenario(SCENARIOS / "tempo_follow.toml")
    assert (sc.task.period_s, sc.tempo.demo_period_s) == (2.0, 2.4)
    m = tempo_metrics()
    assert m["omega_lock_1pct_demo_periods"] <= 5.0
    assert m["omega_error_pct_per_demo_period"][-1] < 1.0
    before = m["omega_error_pct_per_period"][: sc.tempo.lead_first_period - 1]
    assert max(before) < 1.0


def test_tempo_follow_follows_the_new_tempo_within_5_periods() -> None:
    """The person leads at 1.8 s from period 9: Ω̂ within 2 % for good within 5 periods of the
    new tempo, and in every DMP period from the 5th after the change on."""
    first = load_scenario(SCENARIOS / "tempo_follow.toml").tempo.lead_first_period
    m = tempo_metrics()
    assert m["omega_lock_2pct_lead_periods"] <= 5.0
    assert max(m["omega_error_pct_per_period"][first + 3 :]) < 2.0


def test_tempo_follow_keeps_the_shape_and_the_force() -> None:
    """The learned x(φ) within 5 mm of the demonstrated stroke once the phase is locked (the last
    demonstration period, the periods before the change and from the 5th after it); the force
    RMS below 0.5 N from the 5th period after the change on."""
    first = load_scenario(SCENARIOS / "tempo_follow.toml").tempo.lead_first_period
    m = tempo_metrics()
    shape = m["shape_error_m_per_period"]
    assert m["shape_error_m_per_demo_period"][-1] < 0.005
    assert max(shape[: first - 1]) < 0.005
    assert max(shape[first + 3 :]) < 0.005
    assert max(m["force_rms_per_period"][first + 3 :]) < 0.5


def test_tempo_follow_with_a_constant_phase_at_the_told_period_fails() -> None:
    """The same scenario with Ω fixed at the told 2π / 2 s: the DMP learns a smeared stroke, its
    Ω is 20 % off (10 % after the change), the force goes off while the person leads, and when
    they let go the smeared stroke at the DMP's own pace takes joint 3 past its rating (1.15):
    the joint-speed monitor stops the run in the first period after the lead (t = 48.1 s)."""
    tempo = load_scenario(SCENARIOS / "tempo_follow.toml").tempo
    r = result_with("tempo_follow", "dmp.phase_source=constant").runs["diff"]
    assert r.status == "joint_speed_limit"
    assert r.reason is not None and r.reason.startswith("joint 3 at ")
    m = r.metrics
    assert len(m["force_rms_per_period"]) == tempo.last_lead_period + 1
    assert m["omega_lock_1pct_demo_periods"] is None
    assert min(m["omega_error_pct_per_demo_period"]) == pytest.approx(20.0)
    assert min(m["omega_error_pct_per_period"][tempo.lead_first_period :]) == pytest.approx(10.0)
    assert min(m["shape_error_m_per_period"][:-1]) > 0.02  # the stopped period is partial
    assert max(m["force_rms_per_period"][tempo.lead_first_period + 3 :]) > 0.5


# --- every scenario also runs with the LWR 4+ and the Panda ------------------------------------

needs_panda = pytest.mark.skipif(
    not panda.available(), reason="example-robot-data (extra 'robots') is not installed"
)


PANDA_WAVE = (
    "the Panda on the wave: in period 1, while the tilt DOFs first learn the wave's profile, joint "
    "3 reaches 1.12 of its rating for 32 ms at t = 1.1-1.19 s (seeds 1 and 2: 1.06, 1.11; from "
    "period 2 on within, 0.97 and 0.95) and the monitor stops the run: with eq. (29)'s series "
    "tilt stiffness the CoP turns the estimate about three times as far while the face bears on "
    "its edge, the learned tilt swings faster than the governor's table (the last period's "
    "path) foresaw, and its scale falls from 1 to 0.31 only after the rise. With the mount's "
    "stiffness alone the peak was 0.969 (docs/limitations.md)"
)


def _robot_cases() -> list[object]:
    cases: list[object] = []
    for name in sorted(p.stem for p in SCENARIOS.glob("*.toml")):
        cases.append(pytest.param(name, "lwr4", id=f"{name}-lwr4"))
        marks = [needs_panda]
        if name == "wavy_surface":
            marks.append(pytest.mark.xfail(strict=True, reason=PANDA_WAVE))
        cases.append(pytest.param(name, "panda", marks=marks, id=f"{name}-panda"))
    return cases


@pytest.mark.parametrize(("name", "robot"), _robot_cases())
def test_every_scenario_runs_with_other_robots(name: str, robot: str) -> None:
    sc = load_scenario(SCENARIOS / f"{name}.toml", [f"robot={robot}", "task.periods=3"])
    out = run(sc)
    for r in out.runs.values():
        assert r.status == "ok", (name, r.name, r.reason)
        assert max(r.metrics["joint_speed_peak_per_period"]) <= 1.0, (name, r.name)
        assert r.metrics["contact_fraction"] > 0.5
        x = r.series["tool_pos"][:, 0]
        assert x.max() - x.min() > 0.2  # it wipes the whole ±0.12 m stroke


@needs_panda
def test_tilted_compare_with_the_panda() -> None:
    """Fig. 4 on the Panda (60 periods): Diff below 0.5 N at period 20, Direct ends below the
    velocity-resolved baseline, hysteresis ordered as on the iiwa. (H(diff) and H(direct) are both
    at the noise floor, 0.048 N here; their order is that of this seed, not a margin.)"""
    res = run(load_scenario(SCENARIOS / "tilted_compare.toml", ["robot=panda"]))
    r = {m: res.runs[m] for m in ("velocity_resolved", "direct", "diff")}
    for run_ in r.values():
        assert run_.status == "ok", run_.reason
    vr, di, df = (list(r[m].metrics["force_rms_per_period"]) for m in r)
    assert len(di) == 60
    assert df[19] < 0.5
    assert di[59] < vr[59]
    h = {m: r[m].metrics["hysteresis"] for m in r}
    assert h["diff"] <= h["direct"] < h["velocity_resolved"]
    assert h["velocity_resolved"] > 1.0


# --- surface-normal following ------------------------------------------------------------------


def robot_sets(robot: str) -> tuple[str, ...]:
    """The ``--set`` for ``robot`` (none for the default iiwa 14: its run is shared)."""
    return () if robot == "iiwa14" else (f"robot={robot}",)


def normal_figures(res: ScenarioResult, run_name: str) -> dict[str, float]:
    """RMS20 of the normal force and of the tool-axis angle, and the contact share from period 3
    (periods are equally long, so the mean of the per-period shares)."""
    r = res.runs[run_name]
    assert r.status == "ok", r.reason
    m = r.metrics
    assert len(m["normal_force_rms_per_period"]) == 20
    return {
        "force": m["normal_force_rms_per_period"][19],
        "axis": m["tool_axis_error_deg_per_period"][19],
        "contact": float(np.mean(m["contact_fraction_per_period"][2:])),
    }


KUKA = ["iiwa14", "lwr4"]


@pytest.mark.parametrize("robot", KUKA)
def test_steep_tilt_following_keeps_force_axis_and_contact(robot: str) -> None:
    res = result_with("steep_tilt", *robot_sets(robot))
    f = normal_figures(res, "diff")
    assert f["force"] < 0.5
    assert f["axis"] < 3.0
    assert f["contact"] >= 0.99
    assert joint_speed_peak(res, "diff") <= 1.0  # iiwa 0.98, LWR 4+ 0.63: within their ratings


@pytest.mark.parametrize("robot", KUKA)
def test_steep_tilt_following_beats_the_fixed_tool_on_both(robot: str) -> None:
    res = result_with("steep_tilt", *robot_sets(robot))
    on, off = normal_figures(res, "diff"), normal_figures(res, "diff_fixed")
    assert on["axis"] < off["axis"]
    assert on["force"] < off["force"]


@pytest.mark.parametrize("robot", KUKA)
def test_steep_tilt_only_the_pad_touches_the_board(robot: str) -> None:
    """With following, nothing but the pad (the flat face's elements) touches the 20° board: its
    edge toward the robot rises by the board's half length times sin 20° (with 0.30 m the LWR 4+'s
    forearm struck it at the far end of the stroke, 141 N m on joint 2)."""
    sc = load_scenario(
        SCENARIOS / "steep_tilt.toml", [f"robot={robot}", "orientation.compare=false"]
    )
    others: set[tuple[int, int]] = set()

    def tap(cell: WipingCell, t: float) -> None:
        names = element_names(element_count(cell.model))
        pad = {cell.model.geom(name).id for name in names}
        con = cell.data.contact
        for g1, g2 in zip(con.geom1.tolist(), con.geom2.tolist(), strict=True):
            if not pad & {g1, g2}:
                others.add((g1, g2))

    res = run_method(sc, "diff", on_tick=tap)
    assert res.status == "ok", res.reason
    assert others == set()


CURVED = ["wavy_surface", "cylinder_surface", "bowl_surface"]


def joint_speed_peak(res: ScenarioResult, run_name: str) -> float:
    """The peak, over every adaptation period, of the arm's fastest joint against its rating (the
    largest over each tick's physics steps)."""
    return max(res.runs[run_name].metrics["joint_speed_peak_per_period"])


@pytest.mark.parametrize("name", CURVED)
def test_curved_tables_at_2s_meet_the_criteria_within_the_ratings(name: str) -> None:
    """The curved tables at the period asked for (T = 2 s, iiwa 14, 20 periods), with following:
    normal-force RMS20 < 1 N, tool axis < 5°, contact >= 98 %, and no joint above its rating in any
    period — the tempo governor slows the phase where the path needs it (the default disc: wavy
    0.107 N, 3.74°, 100 %, peak 0.98 at a mean period of 5.46 s, 5.65 s from period 5; cylinder
    0.084 N, 1.09°, 100 %, 0.96 at 3.58 s, 3.77 s from period 5; the bowl 0.114 N, 0.86°, 100 %,
    0.84, not slowed)."""
    res = result_with(name)
    f = normal_figures(res, "diff")
    assert f["force"] < 1.0
    assert f["axis"] < 5.0
    assert f["contact"] >= 0.98
    assert joint_speed_peak(res, "diff") <= 1.0
    assert res.runs["diff"].metrics["nominal_period_s_per_period"] == pytest.approx([2.0] * 20)


@pytest.mark.parametrize("name", CURVED)
def test_curved_tables_the_governor_slows_the_stroke_without_shortening_it(name: str) -> None:
    """The tool's stroke, period by period from the second, within 3 % of the stroke the cell was
    commanded (the target's extent: the DMP's path, which the governor executes slower, not
    smaller). Tool against command: wavy 0.991–0.995, the cylinder 0.972–1.008, the bowl (not
    slowed) 0.974–0.978; in period 1, which starts from rest in contact, the bowl's is 0.965."""
    m = result_with(name).runs["diff"].metrics
    tool, commanded = m["stroke_extent_m_per_period"], m["commanded_extent_m_per_period"]
    assert len(tool) == 20
    for k, (a, b) in enumerate(zip(tool, commanded, strict=True), start=1):
        if k > 1:
            assert a == pytest.approx(b, rel=0.03), k


@pytest.mark.parametrize("name", CURVED)
def test_curved_tables_keep_the_demonstrated_stroke(name: str) -> None:
    """The tool's stroke in period 20 within 3 % of the demonstration's (0.24 m), with following
    and without: the curved tables fit the demonstration by least squares (``task.demo_fit``),
    the tip stays on the vertical through the demonstrated x (eq. (25c)), and the cylinder weighs
    the IK's orientation at 0.3 where the elbow reaches its position limit. Measured: wave 0.993,
    cylinder 0.973, bowl 0.975 with following; with (25) and the LWR fit they were 0.968, 0.886
    and 0.938."""
    for run_name in ("diff", "diff_fixed"):
        m = result_with(name).runs[run_name].metrics
        extent = m["stroke_extent_m_per_period"][19]
        assert extent == pytest.approx(m["stroke_extent_m_demonstrated"], rel=0.03), run_name


GOVERNED_BEATS = {"wavy_surface": "7", "cylinder_surface": "3.8"}
"""A constant period, s, at which the scenario still asks the arm beyond its ratings (governor and
monitor off)."""


@pytest.mark.parametrize("name", sorted(GOVERNED_BEATS))
def test_the_governor_beats_asking_for_a_slower_period(name: str) -> None:
    """The governed mean period at T = 2 s is shorter than a constant period that still asks the
    arm beyond its ratings, 6 periods (the wave: 1.06 at 7 s; the cylinder: 1.024 at 3.6 s, 1.013
    at 3.8 s, 0.998 at 4 s): slowing only where the path needs it is faster than slowing it all
    (governed: the wave 5.46 s, the cylinder 3.58 s). Before the curved tables kept the
    demonstrated stroke (eq. (25), the LWR fit): the wave 1.24 at 5.5 s, 1.14 at 6 s, 1.03 at 7 s,
    0.90 at 8 s, governed 5.28 s; the cylinder 1.007 at 3.2 s, 0.99 at 3.3 s, governed 3.01 s."""
    period_s = GOVERNED_BEATS[name]
    slow = result_with(
        name,
        f"task.period_s={period_s}",
        "task.periods=6",
        "orientation.compare=false",
        "control.speed_governor=false",
        "control.joint_speed_stop=false",
    )
    assert joint_speed_peak(slow, "diff") > 1.0
    governed = result_with(name).runs["diff"].metrics["effective_period_s_per_period"]
    assert float(np.mean(governed)) < float(period_s)


def test_cylinder_following_within_the_ratings_on_the_lwr4() -> None:
    """The LWR 4+ (elbow 128 °/s against the iiwa's 75 °/s) at T = 2 s: slowed less than the
    iiwa (a mean period of 2.32 s against 3.58 s)."""
    res = result_with("cylinder_surface", "robot=lwr4", "orientation.compare=false")
    f = normal_figures(res, "diff")
    assert f["force"] < 1.0
    assert f["axis"] < 5.0
    assert f["contact"] >= 0.97
    assert joint_speed_peak(res, "diff") <= 1.0


def test_without_the_governor_the_cylinder_asks_the_iiwa_beyond_its_ratings() -> None:
    """Why the governor: with it off (and the monitor, which would stop it) following the
    cylinder at T = 2 s runs the iiwa's elbow at 1.31 times its rating in 4 periods (2.13 before
    the scenario weighed the IK's orientation at 0.3: the IK now gives up more of the tilt where
    its velocity bounds bind)."""
    res = result_with(
        "cylinder_surface",
        "orientation.compare=false",
        "control.speed_governor=false",
        "control.joint_speed_stop=false",
        "task.periods=4",
    )
    assert joint_speed_peak(res, "diff") > 1.25


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIOS.glob("*.toml")))
def test_every_bundled_scenario_stays_within_the_iiwas_ratings(name: str) -> None:
    """With the defaults (governor and monitor on) no joint of the iiwa 14 exceeds its rated speed
    in any period of any run (the LWR 4+, the Panda: test_every_scenario_runs_with_other_robots)."""
    for run_name, r in result(name).runs.items():
        assert r.status == "ok", (run_name, r.reason)
        assert joint_speed_peak(result(name), run_name) <= 1.0, run_name


def test_wavy_surface_without_following_keeps_contact_and_force() -> None:
    """What the wave allows at this speed: the estimated normal for the force, the tool down."""
    f = normal_figures(result_with("wavy_surface"), "diff_fixed")
    assert f["force"] < 1.0
    assert f["contact"] >= 0.98
