"""The scenario schema: defaults, cross-field checks, and the bundled files all load."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import wiping
from wiping import ConfigError
from wiping.config_io import from_mapping, load_toml, to_mapping
from wiping.scenario import ControlSection, ForceSection, Scenario, TaskSection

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
        Scenario(task=TaskSection(period_s=0.5), control=ControlSection(task_hz=10.0))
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
