"""Acceptance with the flat sponge (``tool.pad = "flat"``, issue 25), while the default is still
the sphere: the bundled scenarios with ``--set tool.pad=flat``, in the style and with the criteria
of ``tests/test_scenarios.py``. Where a figure is not reached the test is a strict expected
failure with the measured numbers (iiwa 14, seed 0)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from wiping.app.experiment import ScenarioResult, load_scenario, run

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
FLAT = "tool.pad=flat"


@cache
def flat(name: str, *sets: str) -> ScenarioResult:
    """A bundled scenario with the flat pad, once per module."""
    return run(load_scenario(SCENARIOS / f"{name}.toml", [FLAT, *sets]))


def figures(res: ScenarioResult, run_name: str) -> dict[str, float]:
    """Period 20's normal-force RMS, tool-axis RMS and mean contact-area fraction, the contact
    share from period 3, the joint-speed peak over every period."""
    from test_scenarios import normal_figures

    m = res.runs[run_name].metrics
    return {
        **normal_figures(res, run_name),
        "area": m["contact_area_fraction_per_period"][19],
        "cop_mm": m["cop_offset_mm_per_period"][19],
        "speed": max(m["joint_speed_peak_per_period"]),
    }


def assert_curved_criteria(f: dict[str, float]) -> None:
    """``tests/test_scenarios.py``'s curved-table criteria at T = 2 s."""
    assert f["force"] < 1.0
    assert f["axis"] < 5.0
    assert f["contact"] >= 0.98
    assert f["speed"] <= 1.0


def test_steep_tilt_without_following_the_face_bears_on_its_edge() -> None:
    """Measured: area 0.143, CoP 61 mm from the centre (the +x edge: 60 mm), normal force 0.16 N."""
    f = figures(flat("steep_tilt"), "diff_fixed")
    assert f["area"] < 0.5
    assert f["cop_mm"] > 50.0
    assert f["speed"] <= 1.0


def test_steep_tilt_with_following_the_whole_face_bears() -> None:
    """Measured: area 1.000, normal force RMS20 0.086 N, axis 0.56°, CoP 2.8 mm, peak 0.958."""
    f = figures(flat("steep_tilt"), "diff")
    assert f["area"] >= 0.9
    assert f["force"] < 0.5
    assert f["axis"] < 3.0
    assert f["contact"] >= 0.99
    assert f["speed"] <= 1.0


@pytest.mark.xfail(
    strict=True,
    reason="measured: the sensor's CoP is 6.49 mm from the contacts' in period 20 (mean over the "
    "period, while sliding; within 4-6 mm in the static presses of test_patch.py); the cause is "
    "not found yet (the sensor's filter lag, the face's inertia and friction torques all enter "
    "the wrench)",
)
def test_steep_tilt_the_sensor_finds_the_centre_of_pressure() -> None:
    m = flat("steep_tilt").runs["diff"].metrics
    assert m["cop_sensor_error_mm_per_period"][19] < 5.0


def test_cylinder_with_the_flat_pad_meets_the_curved_criteria() -> None:
    """Measured: 0.236 N, 2.33°, contact 100 %, peak 0.957; the flat face on the R = 0.3 m drum
    bears along a line across it (area 0.23)."""
    assert_curved_criteria(figures(flat("cylinder_surface"), "diff"))


@pytest.mark.xfail(
    strict=True,
    reason="measured: tool axis RMS20 11.5° (normal force 0.91 N, contact 100 %, peak 0.977): "
    "the 12 cm face spans most of the 16 cm wave and bears on its crests, so the force and the "
    "CoP give the crests' mean normal, not the normal under the face's centre the metric takes "
    "(against the plane under the face: test_wavy_the_face_aligns_with_the_table_under_it)",
)
def test_wavy_with_the_flat_pad_meets_the_curved_criteria() -> None:
    assert_curved_criteria(figures(flat("wavy_surface"), "diff"))


def test_wavy_the_face_aligns_with_the_table_under_it() -> None:
    """What a rigid 12 cm face can align with on the 16 cm wave: the least-squares plane of the
    table under it (``normal_face``). Measured, period 20: tool axis 4.81° from that plane's
    normal with following, 6.71° without (the plane's normal is itself 9.1° RMS from the normal
    under the face's centre, the one the criteria above take)."""
    res = flat("wavy_surface")
    follow = res.runs["diff"].metrics["tool_axis_error_face_deg_per_period"][19]
    fixed = res.runs["diff_fixed"].metrics["tool_axis_error_face_deg_per_period"][19]
    assert follow < 5.0
    assert follow < fixed - 1.0


def test_bowl_with_the_flat_pad_meets_the_curved_criteria() -> None:
    """Measured: 0.271 N, 0.70°, contact 100 %, peak 0.992 (slowed 1.1 %); the rigid face bears
    on its ends in the R = 0.5 m bowl (area 0.19). (Before the governor's brake (G5) the monitor
    stopped it in period 1.)"""
    assert_curved_criteria(figures(flat("bowl_surface"), "diff"))


def test_bowl_with_compliant_elements_meets_the_curved_criteria() -> None:
    """Measured (150 N/m per element): 0.188 N, 0.98°, contact 100 %, area 0.85, peak 0.832."""
    res = flat("bowl_surface", "tool.face_element_stiffness_n_per_m=150")
    assert_curved_criteria(figures(res, "diff"))


def flat_rms(method: str) -> list[float]:
    r = flat("tilted_compare").runs[method]
    assert r.status == "ok", r.reason
    return list(r.metrics["force_rms_per_period"])


def test_tilted_compare_claims_hold_with_the_flat_pad() -> None:
    """The Fig. 4 claims of ``tests/test_scenarios.py`` (60 periods). Measured RMS per period
    1 / 10 / 20 / 60: Diff 3.99 / 0.085 / 0.080 / 0.077 N, Direct 6.27 / 1.99 / 0.460 / 0.091 N,
    velocity-resolved 2.12 / 1.99 / 1.99 / 2.00 N; joint-speed peaks 0.94 / 0.95 / 0.93."""
    vr, di, df = (flat_rms(m) for m in ("velocity_resolved", "direct", "diff"))
    assert len(di) == 60
    assert df[19] < di[19] and df[19] < vr[19] and df[19] < 0.5
    assert di[59] < vr[59]
    assert di[19] < 0.5 * di[0]
    assert df[9] < 0.5 * di[9]
    for r in (vr, di, df):
        assert r[59] <= r[19] + 0.2


def test_area_lissajous_with_the_flat_pad_covers_the_rectangle() -> None:
    """Measured, the dirt map wiping the face's patch (``DirtMap.step_face``): coverage 0.997
    after period 1, 100 % from period 2 (the sphere's disk: 0.971, then 100 %)."""
    m = flat("area_lissajous").runs["diff"].metrics
    assert m["coverage_final"] >= 0.98
    assert m["force_rms_per_period"][19] < 0.5
