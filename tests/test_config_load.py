"""wiping.config.load: bundled names, paths, and ``extends`` (merge, resolution, cycles)."""

from __future__ import annotations

from pathlib import Path

import pytest

from wiping import ConfigError
from wiping.config.load import (
    bundled_scenarios,
    load_scenario,
    merge_tables,
    read_scenario,
)

VALID = (
    "valid: a bundled scenario ({names}) or a path to a .toml file, relative to the file's folder"
)


def _valid() -> str:
    return VALID.format(names=", ".join(bundled_scenarios()))


def test_merge_is_key_by_key_for_tables_and_whole_for_the_rest() -> None:
    base = {"a": 1, "t": {"x": 1, "y": {"p": 1, "q": 2}}, "arr": [1, 2, 3], "runs": [{"m": 1}]}
    top = {"t": {"y": {"q": 20}, "z": 3}, "arr": [9], "runs": [], "b": 2}
    assert merge_tables(base, top) == {
        "a": 1,
        "b": 2,
        "t": {"x": 1, "y": {"p": 1, "q": 20}, "z": 3},
        "arr": [9],
        "runs": [],
    }
    assert base["t"] == {"x": 1, "y": {"p": 1, "q": 2}}  # not modified
    assert merge_tables({"t": {"x": 1}}, {"t": 5}) == {"t": 5}
    assert merge_tables({"t": 5}, {"t": {"x": 1}}) == {"t": {"x": 1}}


def test_a_user_file_extends_a_bundled_scenario_by_name(tmp_path: Path) -> None:
    mine = tmp_path / "mine.toml"
    mine.write_text('extends = "tilted_compare"\nmethods = ["diff"]\n\n[surface]\ntilt_deg = 8.0\n')
    base = load_scenario("tilted_compare")
    sc = load_scenario(mine)
    assert sc.surface.tilt_deg == 8.0
    assert sc.surface.kind == base.surface.kind == "tilted"  # the rest of [surface] is kept
    assert sc.task == base.task
    assert sc.methods == ["diff"]  # arrays are replaced whole
    assert sc.description == base.description
    assert (sc.name, base.name) == ("custom", "tilted_compare")  # name is not inherited
    assert load_scenario(mine, ["surface.tilt_deg=3"]).surface.tilt_deg == 3.0  # --set on top
    assert "extends" not in read_scenario(mine)


def test_extends_takes_a_path_relative_to_the_file_and_chains(tmp_path: Path) -> None:
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "base.toml").write_text(
        'extends = "flat_acquire"\nname = "base"\nseed = 7\n[task]\nperiods = 3\n'
    )
    (tmp_path / "child.toml").write_text(
        'extends = "lib/base.toml"\nname = "child"\n[task]\nperiods = 4\n'
    )
    sc = load_scenario(tmp_path / "child.toml")
    flat = load_scenario("flat_acquire")
    assert (sc.name, sc.seed, sc.task.periods) == ("child", 7, 4)
    assert sc.task.start == flat.task.start and sc.force == flat.force


def test_a_name_that_is_also_a_file_is_the_bundled_scenario(tmp_path: Path) -> None:
    (tmp_path / "flat_acquire").write_text("seed = 99\n")
    (tmp_path / "mine.toml").write_text('extends = "flat_acquire"\n')
    assert load_scenario(tmp_path / "mine.toml").seed == load_scenario("flat_acquire").seed


def load_error(path: Path) -> str:
    """The one-line ConfigError that loading the scenario file ``path`` raises."""
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    return str(info.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            'extends = "tilted_compar"\n',
            "{f}: extends = 'tilted_compar' is not a bundled scenario; ",
        ),
        ("extends = 5\n", "{f}: extends must name a scenario, got 5; "),
        ('extends = ""\n', "{f}: extends must name a scenario, got ''; "),
    ],
)
def test_an_unknown_extends_is_one_line_with_what_is_valid(
    tmp_path: Path, text: str, message: str
) -> None:
    mine = tmp_path / "mine.toml"
    mine.write_text(text)
    assert load_error(mine) == message.format(f=mine) + _valid()


def test_a_missing_extends_file_names_the_file(tmp_path: Path) -> None:
    mine = tmp_path / "mine.toml"
    mine.write_text('extends = "base.toml"\n')
    assert load_error(mine) == (
        f"{mine}: extends = 'base.toml': scenario file not found: {tmp_path / 'base.toml'}"
    )


def test_a_cycle_is_one_line_naming_the_files(tmp_path: Path) -> None:
    a, b, c = (tmp_path / f"{n}.toml" for n in "abc")
    a.write_text('extends = "b.toml"\n')
    b.write_text('extends = "c.toml"\n')
    c.write_text('extends = "b.toml"\n')
    assert load_error(a) == (
        f"{c}: extends makes a cycle ({b} -> {c} -> {b}); a scenario cannot build on itself"
    )
    a.write_text('extends = "a.toml"\n')
    assert load_error(a) == (
        f"{a}: extends makes a cycle ({a} -> {a}); a scenario cannot build on itself"
    )


def test_errors_of_the_merged_scenario_name_the_key(tmp_path: Path) -> None:
    (tmp_path / "bad_base.toml").write_text("[surface\n")
    mine = tmp_path / "mine.toml"
    mine.write_text('extends = "bad_base.toml"\n')
    with pytest.raises(ConfigError, match=r"bad_base\.toml:1:.*invalid TOML"):
        load_scenario(mine)
    mine.write_text('extends = "tilted_compare"\n[surface]\ntilt_dg = 3.0\n')
    assert load_error(mine) == "unknown key 'surface.tilt_dg'; did you mean 'surface.tilt_deg'?"


def test_a_scenario_file_by_path_still_works(tmp_path: Path) -> None:
    mine = tmp_path / "plain.toml"
    mine.write_text('name = "plain"\nseed = 3\n')
    assert (load_scenario(mine).name, load_scenario(str(mine)).seed) == ("plain", 3)
