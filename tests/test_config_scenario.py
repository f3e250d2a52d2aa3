"""The scenario schema: defaults, cross-field checks, and the bundled files all load."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import wiping
from wiping import ConfigError
from wiping.cell import ControlParams
from wiping.config.io import from_mapping, load_toml, to_mapping
from wiping.config.scenario import ForceSection, Scenario, TaskSection, scenario_runs

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_bundled_scenarios_load_and_round_trip(path: Path) -> None:
    sc = from_mapping(Scenario, load_toml(path))
    assert sc.name == path.stem
    assert from_mapping(Scenario, to_mapping(sc)) == sc


def test_package_exposes_run_and_load_scenario() -> None:
    assert wiping.run is wiping.app.experiment.run  # type: ignore[attr-defined]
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
        (["surface.amplitude_m=0.03"], "surface.amplitude_m must be in [0, 0.015], got 0.03"),
        (
            ["control.stiffness_n_per_m=[1000,1000,0]"],
            "control.stiffness_n_per_m must be in [10, 1e+06], got 0",
        ),
        (["dmp.p_min=2", "dmp.p_max=3"], "dmp.p_min must be in [0, p_init (1)], got 2"),
        (["dmp.alpha_z=1e308"], "dmp.alpha_z must be in [0.01, 1000], got 1e+308"),
        (["dmp.beta_z=1e300"], "dmp.beta_z must be in [0.0025, 1000], got 1e+300"),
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


@pytest.mark.parametrize(
    "name",
    ["../../escaped", "/an/absolute/path", "", ".hidden", "a/b", "x" * 101, "a b", "..", "-x"],
)
def test_the_name_is_one_safe_path_component(name: str) -> None:
    """The name is the default output folder (``out/<name>``): it cannot leave ``out/``."""
    with pytest.raises(ConfigError) as exc:
        wiping.load_scenario("flat_acquire", [f"name={name!r}"])
    assert str(exc.value) == (
        "name must be 1 to 100 letters, digits, '_', '.' or '-', starting with a letter or a "
        f"digit (it names the output folder), got {name!r}"
    )


def test_names_that_are_fine() -> None:
    for name in ("flat_acquire", "run-2.v1", "A", "x" * 100):
        assert wiping.load_scenario("flat_acquire", [f"name={name!r}"]).name == name


def test_load_scenario_takes_one_override_as_a_string() -> None:
    assert wiping.load_scenario("flat_acquire", "seed=5").seed == 5
    assert wiping.load_scenario("flat_acquire", None).seed == 0  # type: ignore[arg-type]
    with pytest.raises(ConfigError) as exc:
        wiping.load_scenario("flat_acquire", [5])  # type: ignore[list-item]
    assert str(exc.value) == "--set expects KEY=VALUE text (e.g. force.target_n=12), got 5"


def test_a_task_that_is_not_a_table_is_not_masked_by_a_set(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text("task = 5\n")
    with pytest.raises(ConfigError) as exc:
        wiping.load_scenario(p, ["task.periods=1"])
    assert str(exc.value) == "task must be a table, got 5"


def test_set_of_a_whole_section_keeps_the_file_keys() -> None:
    sc = wiping.load_scenario("flat_acquire", ["task={periods=1}"])
    assert sc.task.periods == 1
    assert (sc.task.demo, sc.task.start, sc.task.variability) == ("online", "above", 0.02)


def test_bundled_scenarios_are_files_only(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import wiping.config.load as load

    (tmp_path / "real.toml").write_text('name = "real"\n')
    (tmp_path / "folder.toml").mkdir()
    monkeypatch.setenv("WIPING_SCENARIOS", str(tmp_path))
    assert list(load.bundled_scenarios()) == ["real"]


@pytest.mark.parametrize(
    ("name", "sets", "message"),
    [
        (
            "tilted_compare",
            ["dmp.phase_source=afo"],
            "dmp.phase_source must be 'constant' with task.demo = 'batch' (the oscillator locks "
            "to the demonstration as it is shown, task.demo = 'online'; a batch fit is given the "
            "period), got 'afo'",
        ),
        (
            "tilted_compare",
            ["tempo.demo_period_s=2.4"],
            "tempo.demo_period_s must be unset with task.demo = 'batch' (a batch fit is cut into "
            "whole periods, so it is given the period; use task.demo = 'online'), got 2.4",
        ),
        (
            "tempo_follow",
            ["dmp.afo.omega_min=4"],
            "dmp.afo.omega_min must be <= 2π / task.period_s = 3.14159 rad/s (the nominal Ω, the "
            "oscillator's guess), got 4",
        ),
        (
            "tempo_follow",
            ["dmp.afo.omega_max=3"],
            "dmp.afo.omega_max must be >= 2π / task.period_s = 3.14159 rad/s (the nominal Ω, the "
            "oscillator's guess), got 3",
        ),
        (
            "tempo_follow",
            ["dmp.afo.omega_max=60"],
            "dmp.afo.omega_max must be < 51.7767 rad/s (the Euler step limit of dmp.alpha_z, "
            "dmp.beta_z times control.task_hz; or set dmp.integrator = 'exact'), got 60",
        ),
        (
            "tempo_follow",
            ["dmp.afo.learning_rate=100"],
            "dmp.afo.learning_rate must be < 2 · control.task_hz / (dmp.afo.n_harmonics + 1) = "
            "100 (above it the series' Euler step overshoots), got 100",
        ),
        (
            "tempo_follow",
            ["dmp.afo.coupling=600"],
            "dmp.afo.coupling must be < 2 · control.task_hz − (dmp.afo.n_harmonics + 1) · "
            "dmp.afo.learning_rate = 495 (above it the oscillator's Euler step overshoots and "
            "cannot converge at the task rate), got 600",
        ),
        (
            "tempo_follow",
            ["control.task_hz=100", "control.physics_hz=1000", "dmp.afo.coupling=196"],
            "dmp.afo.coupling must be < 2 · control.task_hz − (dmp.afo.n_harmonics + 1) · "
            "dmp.afo.learning_rate = 195 (above it the oscillator's Euler step overshoots and "
            "cannot converge at the task rate), got 196",
        ),
        ("tempo_follow", ["dmp.afo.coupling=0"], "dmp.afo.coupling must be in (0, 10000], got 0"),
        (
            "tempo_follow",
            ["dmp.afo.n_harmonics=0"],
            "dmp.afo.n_harmonics must be in [1, 50], got 0",
        ),
        (
            "tempo_follow",
            ["dmp.phase_source=hopf"],
            "dmp.phase_source must be one of 'constant', 'afo', got 'hopf'",
        ),
        (
            "tempo_follow",
            ["tempo.lead_period_s=0.1"],
            "tempo.lead_period_s must be in [0.2, 20], got 0.1",
        ),
    ],
)
def test_oscillator_and_tempo_checks_name_the_scenario_keys(
    name: str, sets: list[str], message: str
) -> None:
    """Bad oscillator parameters (a gain whose Euler step cannot converge at the task rate, Ω
    bounds that exclude the nominal or exceed the DMP's step) are one line naming the key."""
    with pytest.raises(ConfigError) as exc:
        wiping.load_scenario(name, sets)
    assert str(exc.value) == message


def test_the_oscillator_gains_at_the_edge_load() -> None:
    sc = wiping.load_scenario("tempo_follow", ["dmp.afo.coupling=494.9", "dmp.afo.omega_max=51"])
    assert sc.dmp.phase_source == "afo" and sc.dmp.afo.coupling == 494.9
    assert wiping.load_scenario("tempo_follow", ["task.periods=3"]).task.periods == 3  # lead cut


def test_orientation_compare_adds_the_run_without_following() -> None:
    sc = wiping.load_scenario("steep_tilt")
    runs = scenario_runs(sc)
    assert [(name, method) for name, method, _ in runs] == [
        ("diff", "diff"),
        ("diff_fixed", "diff"),
    ]
    assert runs[0][2] is sc
    fixed = runs[1][2].orientation
    assert (fixed.normal, fixed.follow, fixed.compare) == ("estimated", False, False)
    assert dataclasses.replace(runs[1][2], orientation=sc.orientation) == sc
    plain = wiping.load_scenario("tilted_compare")
    assert [name for name, _, _ in scenario_runs(plain)] == plain.methods


def test_the_new_sections_keys_and_defaults_keep_the_paper_scenarios_on_world_z() -> None:
    for name in ("flat_acquire", "tilted_compare", "sinusoidal_surface", "coaching_force"):
        assert not wiping.load_scenario(name).orientation.estimated
    with pytest.raises(ConfigError) as exc:
        wiping.load_scenario("tilted_compare", ["orientation.follow=true"])
    assert str(exc.value) == (
        "orientation.follow must be false with normal = 'z' (the tool follows the estimated "
        "normal: normal = 'estimated'), got true"
    )
    with pytest.raises(ConfigError) as exc:
        wiping.load_scenario("bowl_surface", ["surface.radius_m=0.25"])
    assert str(exc.value).startswith("surface.radius_m must be in [0.2839, 2] for a bowl with")
