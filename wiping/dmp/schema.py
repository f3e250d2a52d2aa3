"""The entries of a DMP state and the checks of their raw values, one line naming what is wrong.

A state (:class:`~wiping.dmp.state.DMPState`, its dict form and the files of
:mod:`wiping.dmp.state_file`) has the entries :data:`META` (schema_version, params, amplitude,
modes, phase_source) and the arrays :data:`ARRAYS` (goal, y, z, weights, P). The checks here
take a value as a parser gave it and hold it to the type its entry needs — a bool is not a
number, a float not an integer, NaN and inf are refused — so that reading never surprises: each
returns the value in canonical form or raises :class:`~wiping.errors.StateFileError`
(``"<where>: <what is wrong>"``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import fields
from typing import Any, TypeGuard

import numpy as np
from numpy.typing import NDArray

from wiping.dmp.params import DMPParams
from wiping.dmp.phase import AFOParams, phase_source_from_state
from wiping.errors import ConfigError, StateFileError

FloatArray = NDArray[np.float64]

SCHEMA_VERSION = 2
READABLE_VERSIONS: tuple[int, ...] = (1, 2)
"""Version 1 differs only in carrying ``n_dofs`` among the params (now the goal's length)."""
ARRAYS: tuple[str, ...] = ("goal", "y", "z", "weights", "P")
"""The arrays of a state."""
META: tuple[str, ...] = ("schema_version", "params", "amplitude", "modes", "phase_source")
"""The entries of a state besides the arrays (an ``.npz`` file's ``meta`` entry)."""
ENTRIES: tuple[str, ...] = (*META, *ARRAYS)
"""Every entry of a state."""
_PERIOD_LIMIT = 2**62
PARAM_TYPES: dict[str, str] = {
    "n_kernels": "int",
    "alpha_z": "number",
    "beta_z": "number?",
    "width_factor": "number",
    "r": "number",
    "forgetting": "number",
    "p_init": "number",
    "p_min": "number",
    "p_max": "number?",
    "integrator": "str",
    "learning_error": "str",
}
"""The DMPParams fields a state stores, each with its type: "int", "number", "number?" (a number
or null) or "str"."""
_AFO_PARAM_TYPES: dict[str, str] = {
    f.name: "int" if f.name == "n_harmonics" else "number" for f in fields(AFOParams)
}
_SOURCE_ENTRIES: dict[str, tuple[str, ...]] = {
    "constant": ("kind", "phase", "period_index", "omega"),
    "afo": ("kind", "phase", "period_index", "omega", "alpha", "beta", "primed", "params"),
}
_SOURCE_OPTIONAL: frozenset[str] = frozenset({"primed"})  # absent in early files: True


def show(value: object) -> str:
    """A short one-line description of ``value`` for a message."""
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, int):
        return (
            repr(value) if value.bit_length() <= 256 else f"an integer of {value.bit_length()} bits"
        )
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        text = repr(value)
        return text if len(text) <= 40 else text[:36] + "...'"
    if isinstance(value, list | tuple):
        n = len(value)
        return f"a list of {n} item{'' if n == 1 else 's'}"
    if isinstance(value, Mapping):
        return "a mapping"
    return f"a value of type {type(value).__name__}"


def is_number(value: object) -> TypeGuard[int | float]:
    """A JSON number: int or float (NumPy's float64 is a float), not a bool."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def is_int(value: object) -> TypeGuard[int]:
    """A JSON integer: int, not a bool."""
    return isinstance(value, int) and not isinstance(value, bool)


def as_float(value: int | float) -> float:
    """``float(value)``; an integer too large for a float is inf."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _check_type(name: str, value: object, kind: str) -> str | None:
    """The problem with ``value`` for a field of type ``kind`` (see PARAM_TYPES), if any."""
    if kind == "int":
        ok, what = is_int(value), "an integer"
    elif kind == "number":
        ok, what = is_number(value), "a number"
    elif kind == "number?":
        ok, what = value is None or is_number(value), "a number or null"
    else:
        ok, what = isinstance(value, str), "a string"
    return None if ok else f"{name} must be {what}, got {show(value)}"


def entries_problem(
    found: Any, expected: tuple[str, ...], optional: frozenset[str] = frozenset()
) -> str | None:
    """The problem with the keys of a mapping (missing first, then unknown), if any."""
    missing = [k for k in expected if k not in found and k not in optional]
    if missing:
        return f"missing entries {missing}"
    unknown = sorted(str(k) for k in found if k not in expected)
    if unknown:
        return f"unknown entries {unknown}"
    return None


def check_version(version: object, where: str) -> int:
    """``version`` if it is a readable schema version, else StateFileError."""
    if not is_int(version):
        raise StateFileError(f"{where}: schema_version must be an integer, got {show(version)}")
    if version not in READABLE_VERSIONS:
        raise StateFileError(
            f"{where}: schema_version {version} is not supported "
            f"(this version of wiping reads schema_version "
            f"{', '.join(str(v) for v in READABLE_VERSIONS)})"
        )
    return version


def _number_list(name: str, value: object) -> list[float]:
    """A list of JSON numbers as floats, else ConfigError."""
    if not isinstance(value, list | tuple) or not all(is_number(v) for v in value):
        raise ConfigError(f"{name} is not a list of numbers")
    return [as_float(v) for v in value]


def phase_source_entry(raw: object, where: str) -> dict[str, Any]:
    """The phase-source entry checked and restored: its canonical form (``get_state()``)."""
    if not isinstance(raw, Mapping):
        raise StateFileError(f"{where}: phase_source must be a mapping, got {show(raw)}")
    try:
        return _restore_phase_source(raw)
    except ConfigError as exc:
        raise StateFileError(f"{where}: invalid phase source: {exc}") from None


def _restore_phase_source(raw: Mapping[Any, Any]) -> dict[str, Any]:
    """Type checks the phase sources do not make (bools, strings), then the restore itself."""
    kind = raw.get("kind")
    if not isinstance(kind, str) or kind not in _SOURCE_ENTRIES:
        opts = ", ".join(repr(k) for k in _SOURCE_ENTRIES)
        raise ConfigError(f"kind must be one of {opts}, got {show(kind)}")
    problem = entries_problem(raw, _SOURCE_ENTRIES[kind], _SOURCE_OPTIONAL)
    if problem:
        raise ConfigError(problem)
    for name in ("phase", "omega"):
        if not is_number(raw[name]):
            raise ConfigError(f"{name} must be a number, got {show(raw[name])}")
    period = raw["period_index"]
    if not is_int(period):
        raise ConfigError(f"period_index must be an integer, got {show(period)}")
    if not -_PERIOD_LIMIT <= period <= _PERIOD_LIMIT:
        raise ConfigError(
            f"period_index must be in [{-_PERIOD_LIMIT}, {_PERIOD_LIMIT}], got {show(period)}"
        )
    state = dict(raw)
    if kind == "afo":
        if "primed" in raw and not isinstance(raw["primed"], bool):
            raise ConfigError(f"primed must be true or false, got {show(raw['primed'])}")
        params = raw["params"]
        if not isinstance(params, Mapping):
            raise ConfigError(f"params must be a mapping, got {show(params)}")
        problem = entries_problem(params, tuple(_AFO_PARAM_TYPES))
        if problem:
            raise ConfigError(f"params: {problem}")
        for name, kind_ in _AFO_PARAM_TYPES.items():
            problem = _check_type(f"params.{name}", params[name], kind_)
            if problem:
                raise ConfigError(problem)
        afo = AFOParams(**params)
        m = afo.n_harmonics + 1
        for name in ("alpha", "beta"):  # before the oscillator allocates its series of m terms
            values = _number_list(name, raw[name])
            if len(values) != m:
                raise ConfigError(f"{name} must have {m} elements, got {len(values)}")
            state[name] = values
        state["params"] = dict(params)
    return phase_source_from_state(state).get_state()


def params_entry(raw: object, version: int, n_dofs: int | None, where: str) -> DMPParams:
    """The params entry, strictly typed and validated by DMPParams, else StateFileError."""
    if not isinstance(raw, Mapping):
        raise StateFileError(f"{where}: params must be a mapping, got {show(raw)}")
    data = dict(raw)
    if version == 1 and "n_dofs" in data:  # version 1 stored the goal's length in the params
        n = data.pop("n_dofs")
        if not is_int(n) or (n_dofs is not None and n != n_dofs):
            raise StateFileError(
                f"{where}: invalid params: n_dofs must be the goal's length ({n_dofs}), "
                f"got {show(n)}"
            )
    missing = [k for k in PARAM_TYPES if k not in data]
    if missing:
        raise StateFileError(f"{where}: invalid params: missing entries {missing}")
    for name, kind in PARAM_TYPES.items():
        problem = _check_type(name, data[name], kind)
        if problem:
            raise StateFileError(f"{where}: invalid params: {problem}")
    try:
        return DMPParams.from_dict(data)
    except (ConfigError, TypeError) as exc:
        raise StateFileError(f"{where}: invalid params: {exc}") from None


def json_array(name: str, value: object, where: str) -> FloatArray:
    """A JSON number, list of numbers or list of equally long lists of numbers, as float64."""
    ok = is_number(value)
    if isinstance(value, list):
        if all(is_number(v) for v in value):
            ok = True
        elif value and all(isinstance(row, list) for row in value):
            width = len(value[0])
            ok = all(len(row) == width and all(is_number(v) for v in row) for row in value)
    if not ok:
        raise StateFileError(f"{where}: {name} is not an array of numbers")
    try:
        return np.array(value, dtype=np.float64)
    except OverflowError:  # an integer beyond the float range
        raise StateFileError(f"{where}: {name} contains NaN or inf") from None
