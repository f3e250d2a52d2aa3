"""Acceptance of the flat sponge beyond what ``tests/test_scenarios.py`` checks with the defaults
(whose pad is the flat sponge's sprung 6 cm disc): the criteria of the face itself (edge contact
without following, full contact with it, the sensed centre of pressure), the disc against the
sphere (``tool.pad = "sphere"``), the 12 × 5 cm rectangle (``tool.face_shape = "rectangle"``)
and the rigid face (``tool.face_element_stiffness_n_per_m = 0``). Where a figure is not reached
the test is a strict expected failure with the measured numbers (iiwa 14, seed 0)."""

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
SPHERE = "tool.pad=sphere"
RIGID = "tool.face_element_stiffness_n_per_m=0"
CURVED = ["wavy_surface", "cylinder_surface", "bowl_surface"]


@cache
def flat(name: str, shape: str = "disc", *sets: str) -> ScenarioResult:
    """A bundled scenario with the flat pad of face ``shape`` (and ``sets``), once per module."""
    return run(load_scenario(SCENARIOS / f"{name}.toml", [f"tool.face_shape={shape}", *sets]))


@cache
def sphere(name: str) -> ScenarioResult:
    """A bundled scenario with the sphere pad, once per module."""
    return run(load_scenario(SCENARIOS / f"{name}.toml", [SPHERE]))


def figures(res: ScenarioResult, run_name: str) -> dict[str, float]:
    """Period 20's normal-force RMS, tool-axis RMS and mean contact-area fraction, the contact
    share from period 3, the joint-speed peak over every period."""
    from test_scenarios import normal_figures

    m = res.runs[run_name].metrics
    face = "contact_area_fraction_per_period" in m  # not the sphere's
    return {
        **normal_figures(res, run_name),
        "area": m["contact_area_fraction_per_period"][19] if face else float("nan"),
        "cop_mm": m["cop_offset_mm_per_period"][19] if face else float("nan"),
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
    """Measured: the disc bears on 3 of its 7 elements (area 0.43), its CoP 24.0 mm from the
    centre (the force-weighted mean of the rim's elements at 30, 15 and 15 mm along the slope);
    the rectangle on 0.19 (60.7 mm, the edge at 60 mm). The 20° table is 15° beyond the mount's
    5°, more than the elements' springs take."""
    f = figures(flat("steep_tilt", shape), "diff_fixed")
    assert f["area"] < 0.5
    assert f["cop_mm"] > 0.75 * EDGE_MM[shape]
    assert f["speed"] <= 1.0


@pytest.mark.parametrize("shape", SHAPES)
def test_steep_tilt_with_following_the_whole_face_bears(shape: str) -> None:
    """Measured: area 1.000 with both; normal-force RMS20 0.063 N (disc) / 0.071 N (rectangle),
    axis 0.33° / 0.68°, peak 0.952 / 0.950."""
    f = figures(flat("steep_tilt", shape), "diff")
    assert f["area"] >= 0.9
    assert f["force"] < 0.5
    assert f["axis"] < 3.0
    assert f["contact"] >= 0.99
    assert f["speed"] <= 1.0


@pytest.mark.parametrize("shape", SHAPES)
def test_steep_tilt_the_sensor_finds_the_centre_of_pressure(shape: str) -> None:
    """Measured: the sensor's CoP (eq. (28)) 1.51 mm (disc) / 1.56 mm (rectangle) RMS from the
    contacts' in period 20, while the face slides. Before (28) compensated the tool's inertia the
    rigid rectangle's was 6.49 mm: the stroke's acceleration times the tool's mass below the
    sensor, its centre of mass 88 mm above the face, moved it by 5.7 mm RMS; with the translation
    alone compensated 2.10 mm (disc) / 2.19 mm, the tool's rotation being left out. What is left
    is mostly the force noise (0.2 N) on the 0.13 m lever."""
    m = flat("steep_tilt", shape).runs["diff"].metrics
    assert m["cop_sensor_error_mm_per_period"][19] < 5.0


@pytest.mark.parametrize("name", CURVED)
def test_the_disc_is_as_good_as_the_sphere_on_the_curved_tables(name: str) -> None:
    """The disc within the curved criteria, its normal force within a tenth of the sphere's or
    below, its contact no less, both within the ratings. Measured RMS20, disc against sphere: the
    wave 0.107 / 0.178 N, the cylinder 0.084 / 0.168 N, the bowl 0.114 / 0.125 N; contact from
    period 3 100 % but the sphere on the wave (96.7 % in period 3, 100 % from period 4: below the
    criteria's 98 %, so the sphere's own criteria are not asserted here). The tool axis:
    :func:`test_the_disc_follows_the_normal_as_closely_as_the_sphere`."""
    disc, ball = figures(flat(name), "diff"), figures(sphere(name), "diff")
    assert_curved_criteria(disc)
    assert ball["speed"] <= 1.0
    assert disc["force"] <= 1.1 * ball["force"]
    assert disc["contact"] >= ball["contact"] - 0.005


@pytest.mark.parametrize("name", CURVED)
def test_the_disc_follows_the_normal_as_closely_as_the_sphere(name: str) -> None:
    """Issue 25's "as good as the sphere" for the tool axis, within a tenth of a degree.
    Measured, tool axis RMS20 to the normal under the centre, disc / sphere: the wave 3.74° /
    4.02°, the cylinder 1.09° / 1.39°, the bowl 0.86° / 1.06°. Before eq. (29) took the elements'
    springs in series with the mount and (28) the tool's rotation, the disc's were 4.36°, 1.60°
    and 1.64° (``docs/method.md``, section 16)."""
    disc, ball = figures(flat(name), "diff"), figures(sphere(name), "diff")
    assert disc["axis"] <= ball["axis"] + 0.1


def test_the_disc_meets_the_curved_criteria_on_the_lwr4_wave() -> None:
    """Measured: 0.208 N, 4.31°, contact 100 %, peak 0.974; the rigid 19-element disc took a
    joint to 1.042 of its rating in period 3 (the sprung face bears the wave's troughs instead of
    bumping over them)."""
    assert_curved_criteria(figures(flat("wavy_surface", "disc", "robot=lwr4"), "diff"))


@pytest.mark.parametrize("name", ["cylinder_surface", "bowl_surface"])
def test_the_rectangle_meets_the_curved_criteria_but_on_the_wave(name: str) -> None:
    """Measured (rectangle, following): cylinder 0.099 N, 1.51°, peak 0.958; bowl 0.151 N,
    0.78°, peak 0.809; contact 100 % from period 3 (area 0.51 / 0.50)."""
    assert_curved_criteria(figures(flat(name, "rectangle"), "diff"))


@pytest.mark.xfail(
    strict=True,
    reason="measured: tool axis RMS20 11.8° (normal force 0.40 N, contact 100 %, peak 0.969): "
    "the 12 cm face spans most of the 16 cm wave, so the force and the CoP give the mean normal "
    "under it, not the normal under the face's centre the metric takes (the 6 cm disc: 3.74°)",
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
    """Measured, period 20, to the plane under the face: the disc 2.07° with following, 12.25°
    without; the rectangle 5.10° and 6.55°."""
    follow, fixed = wavy_face_axis(shape)
    assert follow < fixed


def flat_rms(method: str, shape: str) -> list[float]:
    r = flat("tilted_compare", shape).runs[method]
    assert r.status == "ok", r.reason
    return list(r.metrics["force_rms_per_period"])


def test_tilted_compare_claims_hold_with_the_rectangle() -> None:
    """The Fig. 4 claims of ``tests/test_scenarios.py`` (60 periods; the disc's are there).
    Measured RMS20 VR / Direct / Diff: 1.96 / 0.571 / 0.047 N; joint-speed peaks at most 0.942."""
    vr, di, df = (flat_rms(m, "rectangle") for m in ("velocity_resolved", "direct", "diff"))
    assert len(di) == 60
    assert df[19] < di[19] and df[19] < vr[19] and df[19] < 0.5
    assert di[59] < vr[59]
    assert di[19] < 0.5 * di[0]
    assert df[9] < 0.5 * di[9]
    for r in (vr, di, df):
        assert r[59] <= r[19] + 0.2


def test_area_lissajous_with_the_rectangle_covers_the_rectangle() -> None:
    """Measured, the dirt map wiping the face's patch (``DirtMap.step_face``): coverage 100 %
    (the disc's, the default, in ``tests/test_scenarios.py``)."""
    m = flat("area_lissajous", "rectangle").runs["diff"].metrics
    assert m["coverage_final"] >= 0.98
    assert m["force_rms_per_period"][19] < 0.5


def test_area_wavy_the_sprung_disc_covers_what_the_rigid_one_misses() -> None:
    """Measured: the sprung disc (the default) 100 % (the sphere's drawn disk 99.9 %); the rigid
    disc 71.3 %: it bears on the crests of the 10 mm wave (contact area 0.22 against 0.66) and
    misses the troughs."""
    sprung = flat("area_wavy").runs["diff"].metrics
    rigid = flat("area_wavy", "disc", RIGID).runs["diff"].metrics
    assert sprung["coverage_final"] >= 0.98
    assert rigid["coverage_final"] < 0.8
    assert max(sprung["joint_speed_peak_per_period"]) <= 1.0
