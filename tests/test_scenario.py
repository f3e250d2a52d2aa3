"""The scenario schema: defaults, cross-field checks, and the bundled files all load."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import wiping
from wiping import ConfigError
from wiping.cell import ControlParams
from wiping.config_io import from_mapping, load_toml, to_mapping
from wiping.scenario import ForceSection, Scenario, TaskSection

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_bundled_scenarios_load_and_round_trip(path: Path) -> None:
    sc = from_mapping(Scenario, load_toml(path))
    assert sc.name == path.stem
    assert from_mapping(Scenario, to_mapping(sc)) == sc


def test_package_exposes_run_and_load_scenario() -> None:
    assert wiping.run is wiping.experiment.run  # type: ignore[attr-defined]
    sc = wiping.load_scenario(SCENARIOS / "flat_acquire.toml", ["seed=2"])
    assert sc.seed == 2


def test_period_shorter_than_task_step_is_rejected() -> None:
    with pytest.raises(ConfigError, match=r"^task\.period_s must be at least 10 task steps"):
        Scenario(task=TaskSection(period_s=0.5), control=ControlParams(task_hz=10.0))
    with pytest.raises(ConfigError, match=r"^task\.period_s must be a whole number of task steps"):
        Scenario(task=TaskSection(period_s=2.001))


def test_sinusoidal_force_reference_is_periodic_and_bounded() -> None:
    f = ForceSection(profile="sinusoidal", target_n=6.0, amplitude_n=2.0)
    assert f.reference(0.0) == pytest.approx(6.0)
    assert f.reference(3.14159265 / 2) == pytest.approx(8.0)
    with pytest.raises(
        ConfigError, match=r"^amplitude_n must be < target_n \(6\) for a sinusoidal"
    ):
        ForceSection(profile="sinusoidal", target_n=6.0, amplitude_n=7.0)


def test_methods_are_checked() -> None:
    with pytest.raises(ConfigError, match=r"^methods must be one of 'velocity_resolved', 'direct'"):
        Scenario(methods=["pid"])
    with pytest.raises(ConfigError, match=r"^methods must not repeat a method"):
        Scenario(methods=["diff", "diff"])
    assert dataclasses.replace(Scenario(), robot="lwr4").robot == "lwr4"


def test_load_scenario_takes_a_bundled_name() -> None:
    assert wiping.load_scenario("tilted_compare").surface.tilt_deg == 5.0
    with pytest.raises(ConfigError, match=r"^unknown scenario 'tilted'; available: "):
        wiping.load_scenario("tilted")


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (
            ["sensor.filter_hz=500"],
            "sensor.filter_hz must be < control.physics_hz / 2 (500 Hz), got 500",
        ),
        (
            ["control.physics_hz=0.5", "control.task_hz=0.5", "task.period_s=20"],
            "sensor.filter_hz must be < control.physics_hz / 2 (0.25 Hz), got 20",
        ),
        (["surface.amplitude_m=0.03"], "surface.amplitude_m must be in [0, 0.02], got 0.03"),
        (
            ["control.stiffness_n_per_m=[1000,1000,0]"],
            "control.stiffness_n_per_m must be in (0, 1e+06], got 0",
        ),
        (["dmp.p_min=2", "dmp.p_max=3"], "dmp.p_min must be in [0, 1], got 2"),
        (["dmp.alpha_z=1e308"], "dmp.alpha_z must be in (0, 1000], got 1e+308"),
        (["dmp.beta_z=1e300"], "dmp.beta_z must be in (0, 1000], got 1e+300"),
        (
            ["dmp.alpha_z=1000"],
            "dmp.alpha_z, dmp.beta_z: the Euler step 2π / (task.period_s · control.task_hz) = "
            "0.0125664 must be < 0.00165685 (the stability limit for alpha_z = 1000, "
            "beta_z = 250); lower them, raise control.task_hz, or set dmp.integrator = 'exact'",
        ),
        (
            ["force.target_n=20", "force.safety_limit_n=15"],
            "force.target_n must be < force.safety_limit_n (15), got 20",
        ),
    ],
)
def test_cross_field_constraints_name_the_scenario_keys(sets: list[str], message: str) -> None:
    """A value the schema accepts never fails later inside the run: what couples sections is
    checked when the scenario loads, with the scenario's own key names."""
    with pytest.raises(ConfigError) as exc:
        wiping.load_scenario("tilted_compare", sets)
    assert str(exc.value) == message


def test_the_exact_integrator_lifts_the_euler_limit() -> None:
    sc = wiping.load_scenario("tilted_compare", ["dmp.alpha_z=1000", "dmp.integrator=exact"])
    assert sc.dmp.alpha_z == 1000.0


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (
            ["coaching.perception=kinect"],
            "coaching.perception must be one of 'camera', 'oracle', got 'kinect'",
        ),
        (["coaching.camera.rate_hz=300"], "coaching.camera.rate_hz must be in (0, 250], got 300"),
        (
            ["control.task_hz=20"],
            "coaching.camera.rate_hz must be <= control.task_hz (20), got 30",
        ),
        (["coaching.tracker.hold_s=-1"], "coaching.tracker.hold_s must be in [0, 10], got -1"),
        (
            ["coaching.camera.look_at_m=[0.25, -0.35, 1.1]"],
            "coaching.camera.look_at_m must be at least 0.1 m from position_m, got 0 m",
        ),
    ],
)
def test_camera_keys_are_checked_with_their_scenario_key(sets: list[str], message: str) -> None:
    with pytest.raises(ConfigError) as info:
        wiping.load_scenario(SCENARIOS / "coaching_gesture.toml", sets)
    assert str(info.value) == message


def test_gesture_scenarios_see_through_the_camera_by_default() -> None:
    sc = wiping.load_scenario(SCENARIOS / "coaching_gesture.toml")
    assert sc.coaching.perception == "camera" and sc.coaching.uses_camera
    assert not wiping.load_scenario(SCENARIOS / "coaching_force.toml").coaching.uses_camera
