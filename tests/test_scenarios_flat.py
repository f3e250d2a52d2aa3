"""Acceptance with the flat sponge (``tool.pad = "flat"``, issue 25), while the default is still
the sphere: the bundled scenarios with ``--set tool.pad=flat``, in the style and with the criteria
of ``tests/test_scenarios.py``, for both faces: the 6 cm disc (the flat pad's default face) and the
12 × 5 cm rectangle (``tool.face_shape = "rectangle"``). Where a figure is not reached the test is
a strict expected failure with the measured numbers (iiwa 14, seed 0)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from wiping.app.experiment import ScenarioResult, load_scenario, run
from wiping.scene.face import DISC_RADIUS_M, FACE_HALF_X_M

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SHAPES = ["disc", "rectangle"]
EDGE_MM = {"disc": 1e3 * DISC_RADIUS_M, "rectangle": 1e3 * FACE_HALF_X_M}
"""The distance of the edge a face tilts over from its centre, mm."""


@cache
def flat(name: str, shape: str = "disc", *sets: str) -> ScenarioResult:
    """A bundled scenario with the flat pad of face ``shape``, once per module."""
    keys = ["tool.pad=flat", f"tool.face_shape={shape}", *sets]
    return run(load_scenario(SCENARIOS / f"{name}.toml", keys))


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


@pytest.mark.parametrize("shape", SHAPES)
def test_steep_tilt_without_following_the_face_bears_on_its_edge(shape: str) -> None:
    """Measured: the disc area 0.053, the rectangle 0.143 (its CoP 61 mm from the centre, on the
    +x edge at 60 mm); normal force 0.21 / 0.16 N."""
    f = figures(flat("steep_tilt", shape), "diff_fixed")
    assert f["area"] < 0.5
    assert f["cop_mm"] > 0.8 * EDGE_MM[shape]
    assert f["speed"] <= 1.0


@pytest.mark.parametrize("shape", SHAPES)
def test_steep_tilt_with_following_the_whole_face_bears(shape: str) -> None:
    """Measured: area 1.000 with both; normal-force RMS20 0.090 N (disc) / 0.090 N (rectangle),
    axis 0.31° / 0.35°, peak 0.950 / 0.954."""
    f = figures(flat("steep_tilt", shape), "diff")
    assert f["area"] >= 0.9
    assert f["force"] < 0.5
    assert f["axis"] < 3.0
    assert f["contact"] >= 0.99
    assert f["speed"] <= 1.0


@pytest.mark.parametrize("shape", SHAPES)
def test_steep_tilt_the_sensor_finds_the_centre_of_pressure(shape: str) -> None:
    """Measured: the sensor's CoP (eq. (28)) 2.01 mm (disc) / 1.95 mm (rectangle) RMS from the
    contacts' in period 20, while the face slides. Before (28) compensated the tool's inertia the
    rectangle's was 6.49 mm: the stroke's acceleration times the tool's mass below the sensor
    (0.47 kg), its centre of mass 88 mm above the face, moved it by 5.7 mm RMS; what is left is
    the force noise (0.2 N) on the 0.13 m lever (1.5 mm; 0.39 mm without noise) and the tool's
    rotation, which (28) leaves out."""
    m = flat("steep_tilt", shape).runs["diff"].metrics
    assert m["cop_sensor_error_mm_per_period"][19] < 5.0


@pytest.mark.parametrize("name", ["wavy_surface", "cylinder_surface", "bowl_surface"])
def test_the_disc_meets_the_curved_criteria(name: str) -> None:
    """Measured (disc, following): wave 0.289 N, 4.85°, peak 0.970 (mean period 5.55 s of the
    2 s asked, the governor); cylinder 0.173 N, 1.71°, peak 0.957; bowl 0.221 N, 0.74°, peak
    0.822; contact 100 % from period 3 in all. The sphere: 0.153 / 0.115 / 0.119 N."""
    assert_curved_criteria(figures(flat(name), "diff"))


@pytest.mark.parametrize("name", ["cylinder_surface", "bowl_surface"])
def test_the_rectangle_meets_the_curved_criteria_but_on_the_wave(name: str) -> None:
    """Measured (rectangle, following): cylinder 0.163 N, 1.67°, peak 0.955 (it bears along a
    line across the R = 0.3 m drum: area 0.22); bowl 0.271 N, 0.70°, peak 0.972 (on its ends in
    the R = 0.5 m bowl: area 0.19)."""
    assert_curved_criteria(figures(flat(name, "rectangle"), "diff"))


@pytest.mark.xfail(
    strict=True,
    reason="measured: tool axis RMS20 11.6° (normal force 0.94 N, contact 100 %, peak 0.975): "
    "the 12 cm face spans most of the 16 cm wave and bears on its crests, so the force and the "
    "CoP give the crests' mean normal, not the normal under the face's centre the metric takes "
    "(the 6 cm disc: 4.85°, test_the_disc_meets_the_curved_criteria)",
)
def test_the_rectangle_meets_the_curved_criteria_on_the_wave() -> None:
    assert_curved_criteria(figures(flat("wavy_surface", "rectangle"), "diff"))


def wavy_face_axis(shape: str) -> tuple[float, float]:
    """Period 20's tool-axis error to the plane under the face (``normal_face``) on the wave,
    with following and without."""
    runs = flat("wavy_surface", shape).runs
    key = "tool_axis_error_face_deg_per_period"
    return runs["diff"].metrics[key][19], runs["diff_fixed"].metrics[key][19]


@pytest.mark.parametrize("shape", SHAPES)
def test_wavy_following_brings_the_face_toward_the_table_under_it(shape: str) -> None:
    """Measured, period 20, to the plane under the face: the disc 3.43° with following, 12.9°
    without; the rectangle 5.65° and 6.73° (the plane's normal is about 9° RMS from the one under
    the rectangle's centre)."""
    follow, fixed = wavy_face_axis(shape)
    assert follow < fixed


def test_bowl_with_compliant_elements_meets_the_curved_criteria() -> None:
    """Measured (the rectangle, 150 N/m per element): 0.188 N, 0.98°, contact 100 %, area 0.85,
    peak 0.832."""
    res = flat("bowl_surface", "rectangle", "tool.face_element_stiffness_n_per_m=150")
    assert_curved_criteria(figures(res, "diff"))


def flat_rms(method: str, shape: str) -> list[float]:
    r = flat("tilted_compare", shape).runs[method]
    assert r.status == "ok", r.reason
    return list(r.metrics["force_rms_per_period"])


@pytest.mark.parametrize("shape", SHAPES)
def test_tilted_compare_claims_hold_with_the_flat_pad(shape: str) -> None:
    """The Fig. 4 claims of ``tests/test_scenarios.py`` (60 periods). Measured RMS20 VR / Direct
    / Diff: the disc 1.96 / 0.472 / 0.052 N, the rectangle 1.99 / 0.460 / 0.080 N; joint-speed
    peaks at most 0.95."""
    vr, di, df = (flat_rms(m, shape) for m in ("velocity_resolved", "direct", "diff"))
    assert len(di) == 60
    assert df[19] < di[19] and df[19] < vr[19] and df[19] < 0.5
    assert di[59] < vr[59]
    assert di[19] < 0.5 * di[0]
    assert df[9] < 0.5 * di[9]
    for r in (vr, di, df):
        assert r[59] <= r[19] + 0.2


@pytest.mark.parametrize("shape", SHAPES)
def test_area_lissajous_with_the_flat_pad_covers_the_rectangle(shape: str) -> None:
    """Measured, the dirt map wiping the face's patch (``DirtMap.step_face``): coverage 100 %
    with either face (the rectangle 0.997 after period 1; the sphere's disk 0.971)."""
    m = flat("area_lissajous", shape).runs["diff"].metrics
    assert m["coverage_final"] >= 0.98
    assert m["force_rms_per_period"][19] < 0.5


@pytest.mark.xfail(
    strict=True,
    reason="measured: the joint-speed peak is 1.042 of a rating in period 3 and the tool axis "
    "5.80° from the normal under the centre (normal force 0.417 N): on the LWR 4+ the governor "
    "does not keep the disc's third period on the wave within the ratings (for less than the "
    "monitor's 5 ms)",
)
def test_the_disc_meets_the_curved_criteria_on_the_lwr4_wave() -> None:
    assert_curved_criteria(figures(flat("wavy_surface", "disc", "robot=lwr4"), "diff"))


@pytest.mark.xfail(
    strict=True,
    reason="measured: coverage 53.6 % (the sphere's drawn disk 99.9 %): a rigid face bears only "
    "on the crests of the 10 mm wave (contact area 0.13) and never reaches the troughs",
)
def test_area_wavy_with_the_rigid_disc_covers_the_rectangle() -> None:
    assert flat("area_wavy").runs["diff"].metrics["coverage_final"] >= 0.98


def test_area_wavy_with_a_compliant_disc_cleans_most_of_it() -> None:
    """Measured (150 N/m per element): coverage 94.5 % (velocity-resolved 81.7 %), contact area
    0.59, normal-force RMS of the last period 0.31 N, peak 0.682."""
    res = flat("area_wavy", "disc", "tool.face_element_stiffness_n_per_m=150")
    m = res.runs["diff"].metrics
    assert m["coverage_final"] >= 0.9
    assert max(m["joint_speed_peak_per_period"]) <= 1.0
