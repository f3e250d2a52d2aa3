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
    """Measured: area 1.000, normal force RMS20 0.090 N, axis 0.35°, CoP 1.7 mm, peak 0.954."""
    f = figures(flat("steep_tilt"), "diff")
    assert f["area"] >= 0.9
    assert f["force"] < 0.5
    assert f["axis"] < 3.0
    assert f["contact"] >= 0.99
    assert f["speed"] <= 1.0


def test_steep_tilt_the_sensor_finds_the_centre_of_pressure() -> None:
    """Measured: the sensor's CoP (eq. (28)) 1.95 mm RMS from the contacts' in period 20, while
    the face slides (3.23 mm without following). Before (28) compensated the tool's inertia it
    was 6.49 mm: the stroke's acceleration times the tool's mass below the sensor (0.47 kg), its
    centre of mass 88 mm above the face, moved it by 5.7 mm RMS; what is left is the force noise
    (0.2 N) on the 0.13 m lever (1.5 mm; 0.39 mm without noise) and the tool's rotation, which
    (28) leaves out."""
    m = flat("steep_tilt").runs["diff"].metrics
    assert m["cop_sensor_error_mm_per_period"][19] < 5.0


def test_cylinder_with_the_flat_pad_meets_the_curved_criteria() -> None:
    """Measured: 0.163 N, 1.67°, contact 100 %, peak 0.955; the flat face on the R = 0.3 m drum
    bears along a line across it (area 0.22)."""
    assert_curved_criteria(figures(flat("cylinder_surface"), "diff"))


@pytest.mark.xfail(
    strict=True,
    reason="measured: tool axis RMS20 11.6° (normal force 0.94 N, contact 100 %, peak 0.975): "
    "the 12 cm face spans most of the 16 cm wave and bears on its crests, so the force and the "
    "CoP give the crests' mean normal, not the normal under the face's centre the metric takes "
    "(against the plane under the face: test_wavy_the_face_aligns_with_the_table_under_it)",
)
def test_wavy_with_the_flat_pad_meets_the_curved_criteria() -> None:
    assert_curved_criteria(figures(flat("wavy_surface"), "diff"))


def wavy_face_axis() -> tuple[float, float]:
    """Period 20's tool-axis error to the plane under the face (``normal_face``) on the wave,
    with following and without."""
    runs = flat("wavy_surface").runs
    key = "tool_axis_error_face_deg_per_period"
    return runs["diff"].metrics[key][19], runs["diff_fixed"].metrics[key][19]


def test_wavy_following_brings_the_face_toward_the_table_under_it() -> None:
    """Measured, period 20: 5.65° with following, 6.73° without."""
    follow, fixed = wavy_face_axis()
    assert follow < fixed


@pytest.mark.xfail(
    strict=True,
    reason="measured: 5.65° from the plane under the face in period 20 (6.73° without following; "
    "the plane's normal is about 9° RMS from the one under the face's centre): the face aligns "
    "with what it bears on, the crests, which the least-squares plane only approximates",
)
def test_wavy_the_face_aligns_with_the_table_under_it() -> None:
    """What a rigid 12 cm face can align with on the 16 cm wave: the least-squares plane of the
    table under it, within the curved criteria's 5°."""
    follow, _ = wavy_face_axis()
    assert follow < 5.0


def test_bowl_with_the_flat_pad_meets_the_curved_criteria() -> None:
    """Measured: 0.271 N, 0.70°, contact 100 %, peak 0.972 (slowed 0.2 %); the rigid face bears
    on its ends in the R = 0.5 m bowl (area 0.19). (Before the governor's brake (G5) the monitor
    stopped it in period 1; so it did with the tool's rotation in eq. (28)'s inertia
    compensation, at 75.4 deg/s on joint 4, 3 seeds of 4.)"""
    assert_curved_criteria(figures(flat("bowl_surface"), "diff"))


def test_bowl_with_compliant_elements_meets_the_curved_criteria() -> None:
    """Measured (150 N/m per element): 0.189 N, 1.03°, contact 100 %, area 0.85, peak 0.831."""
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
