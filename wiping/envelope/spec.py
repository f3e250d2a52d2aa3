"""Envelope files: a base scenario, the methods, the factors and their levels, and a design.

An envelope file (TOML) says which conditions to run::

    name = "default"
    scenario = "tilted_compare"          # a bundled scenario name or a path (relative to the file)
    methods = ["velocity_resolved", "direct", "diff"]
    periods = 60                         # adaptation periods per run (--periods overrides)
    sets = []                            # KEY=VALUE overrides of the base, as --set
    design = "one_at_a_time"             # or "full_factorial"

    [factors]                            # any scenario key, with its levels
    robot = ["iiwa14", "lwr4"]
    surface.tilt_deg = [0.0, 5.0, 10.0]

    [corners.fast_noisy]                 # named conditions (any scenario keys)
    task.period_s = 1.5
    sensor.noise_std_n = 0.5

    [sweep]
    hard = ["fast_noisy", "task.period_s=1.5"]   # conditions `wiping sweep` takes its gains from

Designs (``docs/envelope.md``):

- ``one_at_a_time``: the base (condition ``nominal``), then every level of every factor that differs
  from the base's value with the other factors at the base (condition ``KEY=LEVEL``), then the
  corners;
- ``full_factorial``: every combination of the levels (condition ``KEY=LEVEL,KEY=LEVEL,...``), then
  the corners.

Everything is checked when the file is loaded, before any run starts: the keys against the scenario
schema (the closest valid key is suggested), the levels (at least one, each one a value the schema
accepts), and every condition as a whole scenario. A problem is one line, prefixed with the file.
"""

from __future__ import annotations

import copy
import itertools
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from wiping.config.io import apply_overrides, check_key, from_mapping, load_toml
from wiping.config.load import read_scenario
from wiping.config.scenario import METHODS, Scenario
from wiping.errors import ConfigError
from wiping.util.resources import bundled

DESIGNS = ("one_at_a_time", "full_factorial")
NOMINAL = "nominal"


def bundled_envelopes() -> dict[str, Path]:
    """Name → path of every bundled envelope TOML (``$WIPING_ENVELOPES`` replaces their folder;
    :func:`wiping.util.resources.bundled`)."""
    return bundled("envelopes")


def resolve_envelope(name_or_path: str | os.PathLike[str]) -> Path:
    """A bundled envelope name (``default``) or a path to a TOML file."""
    arg = str(name_or_path)
    bundled = bundled_envelopes()
    if arg in bundled:
        return bundled[arg]
    p = Path(arg)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ConfigError(f"envelope file not found: {p}")
        return p
    names = ", ".join(bundled) or "(none found)"
    raise ConfigError(f"unknown envelope {arg!r}; available: {names}")


@dataclass(frozen=True)
class SweepSection:
    """``[sweep]``: the envelope's hard conditions, by name, for ``wiping sweep``."""

    hard: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class EnvelopeFile:
    """The keys of an envelope file (module docstring); ``factors`` and ``corners`` are tables
    whose (possibly dotted) keys are scenario keys."""

    name: str = "envelope"
    description: str = ""
    scenario: str = "tilted_compare"
    methods: list[str] = field(default_factory=lambda: list(METHODS))
    periods: int = 60
    sets: list[str] = field(default_factory=list)
    design: Literal["one_at_a_time", "full_factorial"] = "one_at_a_time"
    factors: dict[str, Any] = field(default_factory=dict)
    corners: dict[str, Any] = field(default_factory=dict)
    sweep: SweepSection = field(default_factory=SweepSection)


@dataclass(frozen=True)
class Condition:
    """One cell of the envelope: the base scenario with ``sets`` applied.

    Attributes:
        name: ``nominal``, ``KEY=LEVEL`` (one factor), ``KEY=LEVEL,...`` (factorial) or a corner's
            name.
        kind: ``"nominal"``, ``"factor"``, ``"factorial"`` or ``"corner"``.
        sets: the (dotted key, value) pairs applied to the base.
        values: the value every factor has in this condition (read from the resolved scenario).
        scenario: the resolved scenario (all methods, the envelope's periods).
    """

    name: str
    kind: str
    sets: tuple[tuple[str, Any], ...]
    values: dict[str, Any]
    scenario: Scenario


@dataclass(frozen=True)
class Envelope:
    """A loaded, fully validated envelope (see :func:`load_envelope`).

    Attributes:
        name, description: from the file.
        path: the file.
        base: the base scenario's name or path, as written.
        methods: the force laws run in every condition.
        periods: adaptation periods per run.
        design: ``"one_at_a_time"`` or ``"full_factorial"``.
        factors: (key, levels) in the file's order.
        conditions: every condition, in the design's order.
        hard: the names of the sweep's hard conditions.
    """

    name: str
    description: str
    path: Path
    base: str
    methods: tuple[str, ...]
    periods: int
    design: str
    factors: tuple[tuple[str, tuple[Any, ...]], ...]
    conditions: tuple[Condition, ...]
    hard: tuple[str, ...]

    def condition(self, name: str) -> Condition:
        """The condition called ``name`` (ConfigError listing the names otherwise)."""
        for c in self.conditions:
            if c.name == name:
                return c
        names = ", ".join(c.name for c in self.conditions)
        raise ConfigError(f"{self.path}: no condition {name!r}; conditions: {names}")

    @property
    def factor_keys(self) -> tuple[str, ...]:
        """The factors' dotted keys."""
        return tuple(k for k, _ in self.factors)


def flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"surface": {"tilt_deg": x}}`` → ``{"surface.tilt_deg": x}`` (TOML dotted keys), leaving
    lists and scalars as leaves."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping):
            out.update(flatten(v, key))
        else:
            out[key] = v
    return out


def value_at(obj: Any, key: str) -> Any:
    """The value at dotted ``key`` of a scenario (tuples as lists; ``None`` below an optional
    section that is not set)."""
    for part in key.split("."):
        if obj is None:
            return None
        obj = getattr(obj, part)
    return list(obj) if isinstance(obj, tuple) else obj


def _set(data: dict[str, Any], key: str, value: Any) -> None:
    node = data
    parts = key.split(".")
    for k in parts[:-1]:
        child = node.get(k)
        if not isinstance(child, dict):
            child = {}
            node[k] = child
        node = child
    node[parts[-1]] = copy.deepcopy(value)


def _show(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


class _Builder:
    """Resolves conditions of one envelope file against its base scenario."""

    def __init__(self, path: Path, spec: EnvelopeFile, periods: int) -> None:
        self.path = path
        base = Path(spec.scenario)
        if base.suffix == ".toml" and not base.is_absolute():
            base = path.parent / base
        try:
            data = read_scenario(base if base.suffix == ".toml" else spec.scenario)
            self.base = apply_overrides(data, spec.sets, Scenario)
        except ConfigError as exc:
            raise ConfigError(f"{path}: scenario: {exc}") from None
        self.base["methods"] = list(spec.methods)
        _set(self.base, "task.periods", periods)

    def scenario(self, sets: Sequence[tuple[str, Any]], where: str) -> Scenario:
        data = copy.deepcopy(self.base)
        for key, value in sets:
            _set(data, key, value)
        try:
            return from_mapping(Scenario, data)
        except ConfigError as exc:
            raise ConfigError(f"{self.path}: {where}: {exc}") from None

    def condition(
        self, name: str, kind: str, sets: Sequence[tuple[str, Any]], where: str, keys: Sequence[str]
    ) -> Condition:
        sc = self.scenario(sets, where)
        values = {k: value_at(sc, k) for k in keys}
        return Condition(name, kind, tuple(sets), values, sc)


def _factors(path: Path, spec: EnvelopeFile) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    out = []
    for key, levels in flatten(spec.factors).items():
        try:
            check_key(Scenario, key)
        except ConfigError as exc:
            raise ConfigError(f"{path}: factors: {exc}") from None
        if not isinstance(levels, list):
            raise ConfigError(f"{path}: factor {key} must be a list of levels, got {levels!r}")
        if not levels:
            raise ConfigError(f"{path}: factor {key} has no levels (give at least one)")
        out.append((key, tuple(levels)))
    if not out:
        raise ConfigError(f"{path}: [factors] is empty (give at least one factor with levels)")
    return tuple(out)


def _corners(path: Path, spec: EnvelopeFile) -> list[tuple[str, list[tuple[str, Any]]]]:
    out = []
    for name, table in spec.corners.items():
        if not isinstance(table, Mapping) or not table:
            raise ConfigError(f"{path}: corner {name!r} must be a table of scenario keys")
        sets = list(flatten(table).items())
        for key, _ in sets:
            try:
                check_key(Scenario, key)
            except ConfigError as exc:
                raise ConfigError(f"{path}: corners.{name}: {exc}") from None
        out.append((name, sets))
    return out


def _design(
    b: _Builder, design: str, factors: tuple[tuple[str, tuple[Any, ...]], ...]
) -> list[Condition]:
    keys = [k for k, _ in factors]
    if design == "full_factorial":
        out = []
        for combo in itertools.product(*(levels for _, levels in factors)):
            sets = list(zip(keys, combo, strict=True))
            name = ",".join(f"{k}={_show(v)}" for k, v in sets)
            out.append(b.condition(name, "factorial", sets, f"condition {name}", keys))
        return out
    nominal = b.condition(NOMINAL, "nominal", [], "scenario", keys)
    out = [nominal]
    for key, levels in factors:
        for level in levels:
            name = f"{key}={_show(level)}"
            c = b.condition(
                name, "factor", [(key, level)], f"factor {key}, level {_show(level)}", keys
            )
            if c.values[key] != nominal.values[key]:
                out.append(c)
    return out


def load_envelope(path_or_name: str | os.PathLike[str], periods: int | None = None) -> Envelope:
    """Read and validate an envelope file (a bundled name or a path); ``periods`` overrides the
    file's. Every condition is resolved here, so a bad file fails before any run."""
    path = resolve_envelope(path_or_name)
    spec = from_mapping(EnvelopeFile, load_toml(path))
    if periods is not None and not (isinstance(periods, int) and periods >= 1):
        raise ConfigError(f"--periods must be an integer >= 1, got {periods!r}")
    k = spec.periods if periods is None else periods
    if not spec.methods or any(m not in METHODS for m in spec.methods):
        raise ConfigError(
            f"{path}: methods must list some of {', '.join(METHODS)}, got {spec.methods}"
        )
    factors = _factors(path, spec)
    b = _Builder(path, spec, k)
    conditions = _design(b, spec.design, factors)
    keys = [key for key, _ in factors]
    taken = {c.name for c in conditions}
    for name, sets in _corners(path, spec):
        if name in taken:
            raise ConfigError(f"{path}: corner {name!r} has the name of another condition")
        conditions.append(b.condition(name, "corner", sets, f"corners.{name}", keys))
        taken.add(name)
    for name in spec.sweep.hard:
        if name not in taken:
            raise ConfigError(
                f"{path}: sweep.hard names no condition {name!r}; conditions: "
                + ", ".join(c.name for c in conditions)
            )
    return Envelope(
        name=spec.name,
        description=spec.description,
        path=path,
        base=spec.scenario,
        methods=tuple(spec.methods),
        periods=k,
        design=spec.design,
        factors=factors,
        conditions=tuple(conditions),
        hard=tuple(spec.sweep.hard),
    )
