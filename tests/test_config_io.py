"""Schema-driven config I/O: exact one-line messages for every kind of bad input, round trips."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pytest

from wiping import ConfigError
from wiping.config.io import (
    apply_overrides,
    closest_key,
    from_mapping,
    load_toml,
    parse_override,
    to_mapping,
)
from wiping.util.validation import check_int, check_positive, check_range

# ------------------------------------------------------------------ a small test schema


@dataclass(frozen=True)
class Surface:
    kind: Literal["flat", "tilted", "sine"] = "flat"
    tilt_deg: float = 0.0
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        check_range("tilt_deg", self.tilt_deg, 0.0, 45.0, hi_open=True)
        if self.kind == "flat" and self.tilt_deg != 0.0:
            raise ConfigError("a flat surface cannot be tilted")


@dataclass(frozen=True)
class Force:
    target_n: float = 10.0
    gains: tuple[float, ...] = (1.0, 2.0)

    def __post_init__(self) -> None:
        check_positive("target_n", self.target_n)


@dataclass(frozen=True)
class Coach:
    gain: float = 1.0
    window: int = 5

    def __post_init__(self) -> None:
        check_int("window", self.window, 1)


@dataclass(frozen=True)
class Run:
    name: str
    method: Literal["direct", "diff"] = "direct"


@dataclass(frozen=True)
class Scenario:
    robot: Literal["iiwa14", "lwr4"] = "iiwa14"
    seed: int = 0
    verbose: bool = False
    title: str = ""
    limit_n: float | None = None
    surface: Surface = field(default_factory=Surface)
    force: Force = field(default_factory=Force)
    coach: Coach | None = None
    runs: list[Run] = field(default_factory=list)
    tags: list[str] = field(default_factory=list)
    weights: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_int("seed", self.seed, 0)


FULL = {
    "robot": "lwr4",
    "seed": 3,
    "verbose": True,
    "title": "t",
    "limit_n": 50.0,
    "surface": {"kind": "tilted", "tilt_deg": 10.0, "normal": [0.0, 0.1, 0.9]},
    "force": {"target_n": 12.5, "gains": [1.0, 2.0, 3.0]},
    "coach": {"gain": 0.5, "window": 7},
    "runs": [{"name": "a", "method": "diff"}, {"name": "b", "method": "direct"}],
    "tags": ["x", "y"],
    "weights": {"a": 1.0, "b": 2.0},
}


def err(fn: Callable[..., object], *args: object, **kwargs: object) -> str:
    with pytest.raises(ConfigError) as info:
        fn(*args, **kwargs)
    return str(info.value)


# ------------------------------------------------------------------------------ load_toml


def test_load_toml_reads_nested_tables(tmp_path: Path) -> None:
    p = tmp_path / "s.toml"
    p.write_text('robot = "lwr4"\n[surface]\ntilt_deg = 5\n')
    assert load_toml(p) == {"robot": "lwr4", "surface": {"tilt_deg": 5}}


def test_malformed_toml_names_file_line_and_column(tmp_path: Path) -> None:
    p = tmp_path / "x.toml"
    p.write_text('robot = "lwr4"\n[surface]\ntilt_deg = \n')
    assert err(load_toml, p) == f"{p}:3:12: invalid TOML: Invalid value"


def test_malformed_toml_at_end_of_document_points_at_last_line(tmp_path: Path) -> None:
    p = tmp_path / "x.toml"
    p.write_text('seed = 1\ntitle = "abc\n\n')
    assert err(load_toml, p) == f"{p}:2:13: invalid TOML: Illegal character '\\n'"
    p.write_text('seed = 1\ntitle = "abc')
    assert err(load_toml, p) == f"{p}:2:13: invalid TOML: Unterminated string"


def test_missing_and_non_utf8_files(tmp_path: Path) -> None:
    missing = tmp_path / "nope.toml"
    assert err(load_toml, missing) == f"scenario file not found: {missing}"
    p = tmp_path / "bin.toml"
    p.write_bytes(b"a = 1\n\xff\n")
    assert err(load_toml, p) == f"{p}: invalid TOML: not UTF-8 text (byte 6)"


# --------------------------------------------------------------------------- from_mapping


def test_defaults_and_full_round_trip() -> None:
    assert from_mapping(Scenario, {}) == Scenario()
    sc = from_mapping(Scenario, FULL)
    assert sc.surface == Surface("tilted", 10.0, (0.0, 0.1, 0.9))
    assert sc.force.gains == (1.0, 2.0, 3.0)
    assert sc.coach == Coach(0.5, 7)
    assert sc.runs == [Run("a", "diff"), Run("b", "direct")]
    assert to_mapping(sc) == FULL
    assert list(to_mapping(sc)) == list(FULL)  # field order
    assert from_mapping(Scenario, to_mapping(sc)) == sc
    assert from_mapping(Scenario, to_mapping(Scenario())) == Scenario()


def test_ints_accepted_for_floats_and_types_converted() -> None:
    sc = from_mapping(Scenario, {"limit_n": 5, "force": {"target_n": 12, "gains": [1, 2]}})
    assert isinstance(sc.limit_n, float) and isinstance(sc.force.target_n, float)
    assert sc.force.gains == (1.0, 2.0) and all(isinstance(g, float) for g in sc.force.gains)


def test_to_mapping_makes_plain_types() -> None:
    out = to_mapping({"a": (1, np.float64(2.5)), "b": np.arange(3)})
    assert out == {"a": [1, 2.5], "b": [0, 1, 2]}
    assert type(out["a"][1]) is float and type(out["b"][0]) is int


def test_unknown_key_suggests_closest_with_full_path() -> None:
    assert (
        err(from_mapping, Scenario, {"surface": {"tilt_dg": 5}})
        == "unknown key 'surface.tilt_dg'; did you mean 'surface.tilt_deg'?"
    )
    assert err(from_mapping, Scenario, {"robt": "lwr4"}) == (
        "unknown key 'robt'; did you mean 'robot'?"
    )
    assert err(from_mapping, Scenario, {"coach": {"windw": 3}}) == (
        "unknown key 'coach.windw'; did you mean 'coach.window'?"
    )
    assert err(from_mapping, Scenario, {"runs": [{"name": "a"}, {"nme": "b"}]}) == (
        "unknown key 'runs[1].nme'; did you mean 'runs[1].name'?"
    )


def test_unknown_key_at_wrong_level_points_to_nested_key() -> None:
    assert err(from_mapping, Scenario, {"tilt_deg": 5}) == (
        "unknown key 'tilt_deg'; did you mean 'surface.tilt_deg'?"
    )


def test_unknown_key_without_close_match_lists_valid_keys() -> None:
    assert err(from_mapping, Scenario, {"surface": {"zzz": 1}}) == (
        "unknown key 'surface.zzz'; valid keys in 'surface': kind, tilt_deg, normal"
    )
    assert err(from_mapping, Scenario, {"qqqq": 1}) == (
        "unknown key 'qqqq'; valid keys: robot, seed, verbose, title, limit_n, surface, force, "
        "coach, runs, tags, weights"
    )


def test_missing_required_key() -> None:
    assert (
        err(from_mapping, Scenario, {"runs": [{"method": "diff"}]}) == "missing key 'runs[0].name'"
    )


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"force": {"target_n": "abc"}}, "force.target_n must be a number, got 'abc'"),
        ({"force": {"target_n": True}}, "force.target_n must be a number, got true"),
        ({"seed": 2.5}, "seed must be an integer, got 2.5"),
        ({"seed": True}, "seed must be an integer, got true"),
        ({"verbose": 1}, "verbose must be true or false, got 1"),
        ({"title": 3}, "title must be a string, got 3"),
        ({"limit_n": "x"}, "limit_n must be a number, got 'x'"),
        ({"surface": 3}, "surface must be a table, got 3"),
        ({"coach": "on"}, "coach must be a table, got 'on'"),
        ({"surface": {"normal": [0, 1]}}, "surface.normal must have 3 elements, got 2"),
        ({"surface": {"normal": "up"}}, "surface.normal must be a list of 3 numbers, got 'up'"),
        ({"surface": {"normal": [0, "a", 1]}}, "surface.normal[1] must be a number, got 'a'"),
        ({"force": {"gains": 1.0}}, "force.gains must be a list of numbers, got 1.0"),
        ({"runs": {"name": "a"}}, "runs must be a list of tables, got {'name': 'a'}"),
        ({"tags": ["a", 2]}, "tags[1] must be a string, got 2"),
        ({"weights": {"a": "heavy"}}, "weights.a must be a number, got 'heavy'"),
        ({"weights": [1]}, "weights must be a table, got [1]"),
    ],
)
def test_wrong_type_names_key(data: dict[str, object], message: str) -> None:
    assert err(from_mapping, Scenario, data) == message


def test_literal_lists_valid_values() -> None:
    assert err(from_mapping, Scenario, {"robot": "ur5"}) == (
        "robot must be one of 'iiwa14', 'lwr4', got 'ur5'"
    )
    assert err(from_mapping, Scenario, {"runs": [{"name": "a", "method": "dif"}]}) == (
        "runs[0].method must be one of 'direct', 'diff', got 'dif'"
    )


def test_range_error_reraised_with_dotted_path() -> None:
    assert err(from_mapping, Scenario, {"surface": {"kind": "tilted", "tilt_deg": 50}}) == (
        "surface.tilt_deg must be in [0, 45), got 50"
    )
    assert err(from_mapping, Scenario, {"force": {"target_n": -1}}) == (
        "force.target_n must be > 0, got -1"
    )
    assert err(from_mapping, Scenario, {"coach": {"window": 0}}) == (
        "coach.window must be >= 1, got 0"
    )
    # top level: the field name is already the full key
    assert err(from_mapping, Scenario, {"seed": -2}) == "seed must be >= 0, got -2"


def test_cross_field_error_prefixed_with_table() -> None:
    assert err(from_mapping, Scenario, {"surface": {"tilt_deg": 5}}) == (
        "surface: a flat surface cannot be tilted"
    )


def test_top_level_must_be_a_mapping() -> None:
    assert err(from_mapping, Scenario, [1, 2]) == "config must be a table, got [1, 2]"


def test_from_mapping_with_path_prefix() -> None:
    assert err(from_mapping, Surface, {"tilt_deg": 50, "kind": "sine"}, path="a.b") == (
        "a.b.tilt_deg must be in [0, 45), got 50"
    )


def test_unsupported_field_type_is_a_schema_bug() -> None:
    @dataclass(frozen=True)
    class Bad:
        x: complex = 0j

    with pytest.raises(TypeError, match="unsupported field type"):
        from_mapping(Bad, {"x": 1})


# -------------------------------------------------------------------------------- overrides


@pytest.mark.parametrize(
    ("text", "keys", "value"),
    [
        ("seed=1", ["seed"], 1),
        ("force.target_n=2.5", ["force", "target_n"], 2.5),
        ('title="hello world"', ["title"], "hello world"),
        ("force.gains=[1, 2]", ["force", "gains"], [1, 2]),
        ("verbose=true", ["verbose"], True),
        ("robot=lwr4", ["robot"], "lwr4"),
        (" surface.kind = sine ", ["surface", "kind"], "sine"),
        ("title=", ["title"], ""),
        ("title=a=b", ["title"], "a=b"),
        ("title=2024-01-01", ["title"], "2024-01-01"),
        ("coach={gain = 2.0}", ["coach"], {"gain": 2.0}),
    ],
)
def test_parse_override_values(text: str, keys: list[str], value: object) -> None:
    k, v = parse_override(text)
    assert k == keys
    assert v == value and type(v) is type(value)


def test_parse_override_inf_is_a_float() -> None:
    _, v = parse_override("limit_n=inf")
    assert isinstance(v, float) and math.isinf(v)


@pytest.mark.parametrize("text", ["seed", "=3", "a..b=1", ".a=1", "a.=1", "a b=1"])
def test_parse_override_malformed(text: str) -> None:
    assert err(parse_override, text) == (
        f"--set expects KEY=VALUE with a dotted KEY (e.g. force.target_n=12), got {text!r}"
    )


def test_apply_overrides_sets_nested_values_without_mutating_input() -> None:
    data = {"robot": "iiwa14", "surface": {"kind": "tilted", "tilt_deg": 3}}
    out = apply_overrides(
        data,
        ["surface.tilt_deg=10", "force.target_n=12", "robot=lwr4", "coach.gain=2", "weights.k=1"],
        Scenario,
    )
    assert data == {"robot": "iiwa14", "surface": {"kind": "tilted", "tilt_deg": 3}}
    assert out == {
        "robot": "lwr4",
        "surface": {"kind": "tilted", "tilt_deg": 10},
        "force": {"target_n": 12},
        "coach": {"gain": 2},
        "weights": {"k": 1},
    }
    sc = from_mapping(Scenario, out)
    assert sc.surface.tilt_deg == 10.0 and sc.coach == Coach(gain=2.0)


def test_apply_overrides_later_wins() -> None:
    assert apply_overrides({}, ["seed=1", "seed=2"], Scenario) == {"seed": 2}


def test_override_unknown_key_suggests_closest() -> None:
    assert err(apply_overrides, {}, ["force.targt_n=3"], Scenario) == (
        "unknown key 'force.targt_n' in --set; did you mean 'force.target_n'?"
    )
    assert err(apply_overrides, {}, ["coach.gian=3"], Scenario) == (
        "unknown key 'coach.gian' in --set; did you mean 'coach.gain'?"
    )
    assert err(apply_overrides, {}, ["robott=lwr4"], Scenario) == (
        "unknown key 'robott' in --set; did you mean 'robot'?"
    )
    assert err(apply_overrides, {}, ["tilt_deg=4"], Scenario) == (
        "unknown key 'tilt_deg' in --set; did you mean 'surface.tilt_deg'?"
    )
    assert err(apply_overrides, {}, ["surface.zzz=4"], Scenario) == (
        "unknown key 'surface.zzz' in --set; valid keys in 'surface': kind, tilt_deg, normal"
    )


def test_override_below_a_scalar_is_rejected() -> None:
    assert err(apply_overrides, {}, ["seed.x=1"], Scenario) == (
        "unknown key 'seed.x' in --set; 'seed' is an integer, not a table"
    )
    assert err(apply_overrides, {}, ["runs.name=1"], Scenario) == (
        "unknown key 'runs.name' in --set; 'runs' is a list of tables, not a table"
    )


def test_override_then_from_mapping_reports_type_and_range() -> None:
    data = apply_overrides({}, ["force.target_n=abc"], Scenario)
    assert err(from_mapping, Scenario, data) == "force.target_n must be a number, got 'abc'"
    data = apply_overrides({}, ["surface.kind=sine", "surface.tilt_deg=45"], Scenario)
    assert err(from_mapping, Scenario, data) == "surface.tilt_deg must be in [0, 45), got 45"


def test_closest_key() -> None:
    assert closest_key("tilt_dg", ["kind", "tilt_deg"]) == "tilt_deg"
    assert closest_key("xyz", ["kind", "tilt_deg"]) is None


def test_messages_are_one_line(tmp_path: Path) -> None:
    p = tmp_path / "m.toml"
    p.write_text("a = [1,\n2,,]\n")
    assert not re.search(r"\n", err(load_toml, p))


# ------------------------------------------------------------------- odd inputs (one line each)


def test_set_below_a_key_the_file_has_as_a_scalar_is_an_error() -> None:
    """``task = 5`` in the file is wrong even when ``--set task.periods=1`` follows."""
    assert err(apply_overrides, {"surface": 5}, ["surface.tilt_deg=3"], Scenario) == (
        "surface must be a table, got 5"
    )


def test_set_of_a_whole_table_merges_into_the_file_table() -> None:
    data = {"surface": {"kind": "tilted", "tilt_deg": 3}}
    out = apply_overrides(data, ["surface={tilt_deg = 10}"], Scenario)
    assert out == {"surface": {"kind": "tilted", "tilt_deg": 10}}
    deeper = apply_overrides({"coach": {"gain": 2.0}}, ["coach={window = 3}"], Scenario)
    assert deeper == {"coach": {"gain": 2.0, "window": 3}}


def test_overrides_as_one_string_none_or_non_strings() -> None:
    assert apply_overrides({}, "seed=3", Scenario) == {"seed": 3}  # type: ignore[arg-type]
    assert apply_overrides({"seed": 1}, None, Scenario) == {"seed": 1}  # type: ignore[arg-type]
    assert err(apply_overrides, {}, [5], Scenario) == (
        "--set expects KEY=VALUE text (e.g. force.target_n=12), got 5"
    )
    assert err(apply_overrides, {}, 5, Scenario) == (
        "--set expects KEY=VALUE text or a list of them, got 5"
    )


def test_a_float_for_an_integer_is_shown_as_a_float() -> None:
    data = apply_overrides({}, ["seed=2.0"], Scenario)
    assert err(from_mapping, Scenario, data) == "seed must be an integer, got 2.0"


def test_utf8_bom_is_accepted(tmp_path: Path) -> None:
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbfrobot = 'lwr4'\n[surface]\ntilt_deg = 5\n")
    assert load_toml(p) == {"robot": "lwr4", "surface": {"tilt_deg": 5}}


def test_a_file_over_1_mb_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "big.toml"
    p.write_bytes(b"# " + b"x" * 1_000_000 + b"\n")
    assert err(load_toml, p) == f"{p}: not read: larger than 1 MB, too large for a scenario file"
    assert err(load_toml, "/dev/zero") == (
        "/dev/zero: not read: larger than 1 MB, too large for a scenario file"
    )
