"""The tool's parameters (wiping.scene.tool): ranges and the sponge's spring pre-load."""

from __future__ import annotations

import pytest

from wiping.errors import ConfigError
from wiping.scene.tool import GRAVITY_M_S2, ToolParams, sponge_preload_m


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"k_env_n_per_m": -5.0}, "k_env_n_per_m must be in [100, 100000], got -5"),
        ({"k_env_n_per_m": 0.0}, "k_env_n_per_m must be in [100, 100000], got 0"),
        ({"k_env_n_per_m": 2e5}, "k_env_n_per_m must be in [100, 100000], got 200000"),
        ({"damping_n_s_per_m": -1.0}, "damping_n_s_per_m must be in [0, 10000], got -1"),
        ({"friction": -0.1}, "friction must be in [0, 2], got -0.1"),
        ({"friction": 2.5}, "friction must be in [0, 2], got 2.5"),
        ({"pad_radius_m": 0.1}, "pad_radius_m must be in [0.01, 0.04], got 0.1"),
        ({"contact_solref": (0.0, 1.0)}, "contact_solref[0] must be in (0, 1], got 0"),
        ({"contact_solref": (0.004, 0.0)}, "contact_solref[1] must be > 0, got 0"),
        (
            {"contact_solimp": (0.1, 1.0, 0.002, 0.5, 2.0)},
            "contact_solimp[1] must be in (0, 1), got 1",
        ),
        ({"contact_solimp": (0.1, 0.9)}, "contact_solimp must have 5 elements, got 2"),
        ({"pad": "cube"}, "pad must be one of 'sphere', 'flat', got 'cube'"),
        ({"pad": "Flat"}, "pad must be one of 'sphere', 'flat', got 'Flat'"),
        (
            {"face_tilt_stiffness_nm_per_rad": 0.0},
            "face_tilt_stiffness_nm_per_rad must be in [0.05, 100], got 0",
        ),
        ({"face_tilt_range_deg": 45.0}, "face_tilt_range_deg must be in [0.1, 30], got 45"),
    ],
)
def test_bad_input(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        ToolParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


def test_preload_carries_the_sponge_weight() -> None:
    # k q_ref = m g: the spring holds the sponge's weight at q = 0
    assert sponge_preload_m(0.05, 3000.0) * 3000.0 == pytest.approx(0.05 * GRAVITY_M_S2)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("cube", "tool.pad must be one of 'sphere', 'flat', got 'cube'"),
        ("3", "tool.pad must be a string, got 3"),
    ],
)
def test_a_bad_pad_in_a_scenario_is_one_line(value: str, message: str) -> None:
    from wiping import load_scenario

    with pytest.raises(ConfigError) as exc:
        load_scenario("steep_tilt", [f"tool.pad={value}"])
    assert str(exc.value) == message
