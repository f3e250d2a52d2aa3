"""Where scenarios come from: the bundled files by name, a TOML file by path, and
:func:`load_scenario`, which reads one, applies ``--set`` overrides and validates it."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from wiping.config.io import apply_overrides, from_mapping, load_toml
from wiping.config.scenario import Scenario
from wiping.errors import ConfigError

SCENARIO_DIR = Path(
    os.environ.get("WIPING_SCENARIOS", Path(__file__).resolve().parents[2] / "scenarios")
)
"""Where bundled scenarios live: the repository's ``scenarios/`` (or ``$WIPING_SCENARIOS``)."""


def bundled_scenarios() -> dict[str, Path]:
    """Name → path of every bundled scenario TOML."""
    if not SCENARIO_DIR.is_dir():
        return {}
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml")) if p.is_file()}


def resolve_scenario(name_or_path: str | os.PathLike[str]) -> Path:
    """A bundled scenario name or a TOML path; an unknown name lists the available ones."""
    arg = str(name_or_path)
    bundled = bundled_scenarios()
    if arg in bundled:
        return bundled[arg]
    p = Path(arg)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise ConfigError(f"scenario file not found: {p}")
        return p
    names = ", ".join(bundled) or "(none found)"
    raise ConfigError(f"unknown scenario {arg!r}; available: {names}")


def load_scenario(path: str | os.PathLike[str], sets: Sequence[str] | str | None = ()) -> Scenario:
    """Read a scenario (a bundled name such as ``"flat_acquire"`` or a TOML path), apply
    ``--set``-style ``KEY=VALUE`` overrides (a list of them, one as a string, or ``None``),
    validate."""
    data = load_toml(resolve_scenario(path))
    data = apply_overrides(data, sets, Scenario)
    return from_mapping(Scenario, data)
