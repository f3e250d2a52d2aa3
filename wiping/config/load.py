"""Where scenarios come from: the bundled files by name, a TOML file by path, a file that
``extends`` another, and :func:`load_scenario`, which reads one, applies ``--set`` overrides and
validates it.

``extends``: a scenario file may start with ``extends = "tilted_compare"`` (a bundled scenario's
name) or ``extends = "base.toml"`` (a path, relative to the extending file's folder), then give only
what differs. The result is the base (itself read the same way, so chains work) merged with the
file: tables are merged key by key, recursively; any other value of the file (a number, a string,
an array, an array of tables) replaces the base's whole; a key only in the base is kept. The one
exception is ``name``, which is never inherited: a file that does not set it is ``custom``, as
any file, so that its outputs never replace its base's ``out/<name>``. A chain that comes back to
a file it has read is a cycle and an error.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from wiping.config.io import apply_overrides, from_mapping, load_toml
from wiping.config.scenario import Scenario
from wiping.errors import ConfigError
from wiping.util.resources import bundled

EXTENDS = "extends"
"""The top-level key naming the scenario a file builds on."""
NOT_INHERITED = ("name",)
"""The keys a file that ``extends`` another does not take from it."""


def bundled_scenarios() -> dict[str, Path]:
    """Name → path of every bundled scenario TOML (:func:`wiping.util.resources.bundled`)."""
    return bundled("scenarios")


def resolve_scenario(name_or_path: str | os.PathLike[str]) -> Path:
    """A bundled scenario name or a TOML path; an unknown name lists the available ones."""
    arg = str(name_or_path)
    scenarios = bundled_scenarios()
    if arg in scenarios:
        return scenarios[arg]
    p = Path(arg)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise ConfigError(f"scenario file not found: {p}")
        return p
    names = ", ".join(scenarios) or "(none found)"
    raise ConfigError(f"unknown scenario {arg!r}; available: {names}")


def merge_tables(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``top`` merged in: tables key by key, recursively; any other value of
    ``top`` (arrays included) replaces the base's whole. Neither argument is modified."""
    out = dict(base)
    for key, value in top.items():
        old = out.get(key)
        if isinstance(value, Mapping) and isinstance(old, Mapping):
            out[key] = merge_tables(old, value)
        else:
            out[key] = value
    return out


def _base_path(path: Path, value: object) -> Path:
    """The file that ``extends = value`` in ``path`` names."""
    scenarios = bundled_scenarios()
    valid = (
        f"valid: a bundled scenario ({', '.join(scenarios) or 'none found'}) or a path to a "
        ".toml file, relative to the file's folder"
    )
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{path}: {EXTENDS} must name a scenario, got {value!r}; {valid}")
    if value in scenarios:
        return scenarios[value]
    target = path.parent / value
    if Path(value).suffix == ".toml" or target.is_file():
        if not target.is_file():
            raise ConfigError(f"{path}: {EXTENDS} = {value!r}: scenario file not found: {target}")
        return target
    raise ConfigError(f"{path}: {EXTENDS} = {value!r} is not a bundled scenario; {valid}")


def _read(path: Path, chain: tuple[Path, ...]) -> dict[str, Any]:
    data = load_toml(path)
    if EXTENDS not in data:
        return data
    base_path = _base_path(path, data.pop(EXTENDS))
    key = base_path.resolve()
    seen = [p.resolve() for p in chain]
    if key in seen:
        loop = " -> ".join(str(p) for p in [*chain[seen.index(key) :], base_path])
        raise ConfigError(
            f"{path}: {EXTENDS} makes a cycle ({loop}); a scenario cannot build on itself"
        )
    base = _read(base_path, (*chain, base_path))
    for name in NOT_INHERITED:
        base.pop(name, None)
    return merge_tables(base, data)


def read_scenario(name_or_path: str | os.PathLike[str]) -> dict[str, Any]:
    """The keys of a scenario (a bundled name or a TOML path) as a table, its ``extends`` chain
    merged in (module docstring); not validated (:func:`load_scenario` does that)."""
    path = resolve_scenario(name_or_path)
    return _read(path, (path,))


def load_scenario(path: str | os.PathLike[str], sets: Sequence[str] | str | None = ()) -> Scenario:
    """Read a scenario (a bundled name such as ``"flat_acquire"`` or a TOML path, which may
    ``extend`` another), apply ``--set``-style ``KEY=VALUE`` overrides (a list of them, one as a
    string, or ``None``), validate."""
    data = read_scenario(path)
    data = apply_overrides(data, sets, Scenario)
    return from_mapping(Scenario, data)
