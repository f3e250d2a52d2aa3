"""Generic, schema-driven config I/O: TOML files and ``--set`` overrides to frozen dataclasses.

The schema is a tree of frozen dataclasses; this module knows nothing about specific scenarios.
Every problem with the input raises :class:`~wiping.errors.ConfigError` with a one-line message
that names the offending key by its full dotted path (list elements as ``runs[0].method``):

- malformed TOML: ``<file>:<line>:<col>: invalid TOML: <reason>`` (UTF-8, a byte-order mark
  allowed)
- missing file: ``scenario file not found: <path>``; one over 1 MB:
  ``<path>: not read: larger than 1 MB, too large for a scenario file``
- unknown key: ``unknown key 'surface.tilt_dg'; did you mean 'surface.tilt_deg'?``;
  a key at the wrong level: ``unknown key 'tilt_deg'; did you mean 'surface.tilt_deg'?``;
  no close match: ``unknown key 'surface.zzz'; valid keys in 'surface': kind, tilt_deg``
- unknown ``--set`` key: ``unknown key 'force.targt_n' in --set; did you mean 'force.target_n'?``
- missing required key: ``missing key 'runs[0].name'``
- wrong type: ``force.target_n must be a number, got 'abc'``; ``seed must be an integer, got
  2.0``; a ``--set`` below a key the file has as a non-table: ``task must be a table, got 5``
- bad choice: ``robot must be one of 'iiwa14', 'lwr4', 'panda', got 'ur5'``
- out of range: ``surface.tilt_deg must be in [0, 45), got 50``
- malformed ``--set``:
  ``--set expects KEY=VALUE with a dotted KEY (e.g. force.target_n=12), got 'x'``

Convention for schema authors:
Range and consistency checks live in each dataclass's ``__post_init__`` and use the
:mod:`wiping.util.validation` helpers with the **bare field name** as ``name``
(``check_range("tilt_deg", ...)``), so the message starts with that field name.
:func:`from_mapping` catches the :class:`ConfigError` raised by the constructor and prefixes the
dataclass's dotted path, turning ``tilt_deg must be ...`` into ``surface.tilt_deg must be ...``.
A message that does not start with one of the dataclass's field names (a cross-field check) is
prefixed as ``surface: <message>``; at the top level messages pass through unchanged.
Annotations must be resolvable by :func:`typing.get_type_hints` (define schema classes at module
level). Supported field types: ``float`` (ints accepted), ``int`` (not bool/float), ``bool``,
``str``, ``Literal[...]``, ``tuple[X, ...]``, ``tuple[X, Y, Z]``, ``list[X]``, ``dict[str, X]``,
nested dataclasses, ``X | None`` and ``Any``.
"""

from __future__ import annotations

import codecs
import copy
import dataclasses
import datetime
import difflib
import functools
import numbers
import re
import tomllib
import types
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, TypeVar

from wiping.errors import ConfigError

T = TypeVar("T")

_NONE = type(None)
_POS_RE = re.compile(
    r"^(?P<reason>.*?)\s*\(at (?:line (?P<line>\d+), column (?P<col>\d+)|end of document)\)$"
)
_FIELD_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*")
_KEY_RE = re.compile(r"^[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*$")
_SET_EXAMPLE = "force.target_n=12"
_SET_FORM = f"--set expects KEY=VALUE with a dotted KEY (e.g. {_SET_EXAMPLE})"


# ----------------------------------------------------------------------------------------- TOML


MAX_FILE_BYTES = 1_000_000
"""The largest scenario file read (1 MB); a longer one (or ``/dev/zero``) is refused."""


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file into a dict; any problem becomes a one-line :class:`ConfigError`.

    The text is UTF-8, with or without a byte-order mark, of at most :data:`MAX_FILE_BYTES`.
    """
    p = Path(path)
    try:
        with open(p, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(f"scenario file not found: {p}") from None
    except OSError as exc:
        raise ConfigError(f"cannot read scenario file {p}: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(f"{p}: not read: larger than 1 MB, too large for a scenario file")
    raw = raw.removeprefix(codecs.BOM_UTF8)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: invalid TOML: not UTF-8 text (byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(_toml_error(p, text, str(exc))) from None


def _toml_error(path: Path, text: str, message: str) -> str:
    """``file:line:col: invalid TOML: reason`` from tomllib's ``reason (at line L, column C)``."""
    m = _POS_RE.match(message)
    if m is None:
        return f"{path}: invalid TOML: {message}"
    if m["line"] is not None:
        line, col = int(m["line"]), int(m["col"])
    else:  # "at end of document": point just past the last non-blank character
        body = text.rstrip()
        line = body.count("\n") + 1
        col = len(body) - (body.rfind("\n") + 1) + 1
    return f"{path}:{line}:{col}: invalid TOML: {m['reason']}"


# --------------------------------------------------------------------------------- messages


def closest_key(name: str, candidates: Sequence[str]) -> str | None:
    """The candidate most similar to ``name`` (difflib ratio >= 0.6), or ``None``."""
    matches = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return matches[0] if matches else None


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _show(value: object) -> str:
    """A value as it would read in TOML-ish text: strings quoted, booleans lower case."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = f"{value:g}"
        return f"{text}.0" if value.is_integer() and text.lstrip("-").isdigit() else text
    return repr(value)


def _unknown_key(cls: type, path: str, key: str, *, where: str = "") -> ConfigError:
    names = [name for name, _, _ in _schema(cls)]
    head = f"unknown key '{_join(path, key)}'{where}"
    # A key given at the wrong level (``tilt_deg`` for ``surface.tilt_deg``) beats a fuzzy match.
    leaves = [p for p in _all_paths(cls) if "." in p and p.rsplit(".", 1)[-1] == key]
    guess = leaves[0] if len(leaves) == 1 else closest_key(key, names)
    if guess is not None:
        return ConfigError(f"{head}; did you mean '{_join(path, guess)}'?")
    level = f" in '{path}'" if path else ""
    return ConfigError(f"{head}; valid keys{level}: {', '.join(names)}")


# ----------------------------------------------------------------------------------- schema


@functools.cache
def _schema(cls: type) -> tuple[tuple[str, Any, bool], ...]:
    """``(name, resolved type, required)`` for each init field of dataclass ``cls``."""
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"config_io: {cls!r} is not a dataclass type")
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        out.append((f.name, hints[f.name], required))
    return tuple(out)


def _is_union(tp: Any) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType)


def _dataclass_in(tp: Any) -> type | None:
    """The dataclass type ``tp`` denotes, looking through ``X | None``; else ``None``."""
    if _is_union(tp):
        found = [a for a in typing.get_args(tp) if _dataclass_in(a) is not None]
        return found[0] if len(found) == 1 else None
    return tp if isinstance(tp, type) and dataclasses.is_dataclass(tp) else None


@functools.cache
def _all_paths(cls: type) -> tuple[str, ...]:
    """Every dotted key reachable through nested (possibly optional) dataclasses."""
    out: list[str] = []
    for name, tp, _ in _schema(cls):
        out.append(name)
        sub = _dataclass_in(tp)
        if sub is not None:
            out.extend(f"{name}.{p}" for p in _all_paths(sub))
    return tuple(out)


def _describe(tp: Any) -> str:
    """Human wording of a field type for 'must be ...' messages."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    if origin is Literal:
        return "one of " + ", ".join(_show(a) for a in args)
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        return f"a list of {_plural(args[0])}"
    if origin is tuple:
        return f"a list of {len(args)} {_plural(args[0])}" if len(set(args)) == 1 else "a list"
    if origin is list:
        return f"a list of {_plural(args[0])}" if args else "a list"
    if origin is dict or _dataclass_in(tp) is not None:
        return "a table"
    if _is_union(tp):
        parts = [_describe(a) for a in args if a is not _NONE]
        return " or ".join(parts)
    return repr(tp)


def _plural(tp: Any) -> str:
    words = {float: "numbers", int: "integers", bool: "booleans", str: "strings"}
    return words.get(tp, "tables" if _dataclass_in(tp) is not None else "values")


# ------------------------------------------------------------------------------ from_mapping


def from_mapping(cls: type[T], data: Mapping[str, Any], *, path: str = "") -> T:
    """Build the (nested) frozen dataclass ``cls`` from ``data``, checking keys and types.

    Keys absent from ``data`` take the dataclass defaults; ``path`` is the dotted prefix used in
    messages (``""`` at the top level). Range checks are the dataclasses' own ``__post_init__``;
    their messages are re-raised with ``path`` prefixed (see the module docstring).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path or 'config'} must be a table, got {_show(data)}")
    schema = _schema(typing.cast(type, cls))
    names = {name for name, _, _ in schema}
    for key in data:
        if key not in names:
            raise _unknown_key(cls, path, str(key))
    kwargs: dict[str, Any] = {}
    for name, tp, required in schema:
        if name in data:
            kwargs[name] = _convert(tp, data[name], _join(path, name))
        elif required:
            raise ConfigError(f"missing key '{_join(path, name)}'")
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if not path:
            raise
        msg = str(exc)
        m = _FIELD_RE.match(msg)
        if m is not None and m.group() in names:
            raise ConfigError(f"{path}.{msg}") from None
        raise ConfigError(f"{path}: {msg}") from None


def _convert(tp: Any, value: Any, key: str) -> Any:
    """Check ``value`` against field type ``tp`` and return it in the field's Python type."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any or tp is object:
        return value
    if _is_union(tp):
        if value is None and _NONE in args:
            return None
        options = [a for a in args if a is not _NONE]
        for option in options:
            try:
                return _convert(option, value, key)
            except ConfigError:
                if len(options) == 1:
                    raise
        raise _wrong(tp, value, key)
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise _wrong(tp, value, key)
    if tp is int:
        if isinstance(value, numbers.Integral) and not isinstance(value, bool):
            return int(value)
        raise _wrong(tp, value, key)
    if tp is float:
        if isinstance(value, numbers.Real) and not isinstance(value, bool):
            return float(value)
        raise _wrong(tp, value, key)
    if tp is str:
        if isinstance(value, str):
            return value
        raise _wrong(tp, value, key)
    if origin is Literal:
        if any(type(value) is type(a) and value == a for a in args):
            return value
        raise ConfigError(f"{key} must be {_describe(tp)}, got {_show(value)}")
    if origin in (tuple, list):
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            raise _wrong(tp, value, key)
        if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
            if len(value) != len(args):
                raise ConfigError(f"{key} must have {len(args)} elements, got {len(value)}")
            item_types: Sequence[Any] = args
        else:
            item_types = [args[0] if args else Any] * len(value)
        items = [
            _convert(t, v, f"{key}[{i}]")
            for i, (t, v) in enumerate(zip(item_types, value, strict=True))
        ]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(value, Mapping):
            raise _wrong(tp, value, key)
        val_tp = args[1] if len(args) == 2 else Any
        return {str(k): _convert(val_tp, v, _join(key, str(k))) for k, v in value.items()}
    sub = _dataclass_in(tp)
    if sub is not None:
        return from_mapping(sub, value, path=key)
    raise TypeError(f"config_io: unsupported field type {tp!r} for '{key}'")


def _wrong(tp: Any, value: Any, key: str) -> ConfigError:
    return ConfigError(f"{key} must be {_describe(tp)}, got {_show(value)}")


# -------------------------------------------------------------------------------- to_mapping


def to_mapping(obj: Any) -> Any:
    """The resolved config as plain JSON/TOML-able values, keys in field order.

    Dataclasses become dicts of their init fields, tuples become lists, numpy values become
    Python numbers/lists; ``None`` is kept (JSON ``null``). ``from_mapping(type(x),
    to_mapping(x)) == x`` for any config ``x``.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.init}
    if isinstance(obj, Mapping):
        return {str(k): to_mapping(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_mapping(v) for v in obj]
    if hasattr(obj, "tolist") and callable(obj.tolist):  # numpy arrays and scalars
        return to_mapping(obj.tolist())
    return obj


# --------------------------------------------------------------------------------- overrides


def parse_override(text: str) -> tuple[list[str], object]:
    """Split ``KEY=VALUE`` into the dotted key's parts and the value.

    VALUE is read as a TOML value (``1``, ``2.5``, ``"s"``, ``[1, 2]``, ``true``, ``inf``); if it is
    not one, the bare text is taken as a string, so ``robot=lwr4`` works.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not _KEY_RE.match(key):
        raise ConfigError(f"{_SET_FORM}, got {text!r}")
    raw = raw.strip()
    try:
        parsed = tomllib.loads(f"v = {raw}")
    except tomllib.TOMLDecodeError:
        return key.split("."), raw
    if set(parsed) != {"v"} or isinstance(parsed["v"], (datetime.date, datetime.time)):
        return key.split("."), raw
    return key.split("."), parsed["v"]


def apply_overrides(
    data: Mapping[str, Any], overrides: Sequence[str] | str | None, cls: type
) -> dict[str, Any]:
    """A copy of ``data`` with each ``KEY=VALUE`` of ``overrides`` set at its dotted key.

    ``overrides`` is a list of ``KEY=VALUE`` texts, one such text, or ``None`` (none). Keys are
    checked against the dataclass schema ``cls`` (through nested and optional nested dataclasses;
    below a ``dict[str, X]`` field any key is allowed). A table value (``task={periods=1}``) is
    merged into the table ``data`` has there, key by key, as the dotted keys would be. Types and
    ranges are left to the :func:`from_mapping` call that follows, except that a key ``data``
    has as a non-table cannot be set below (``task = 5`` and ``--set task.periods=1``).
    """
    if overrides is None:
        overrides = ()
    elif isinstance(overrides, str):
        overrides = (overrides,)
    elif not isinstance(overrides, Sequence):
        raise ConfigError(f"--set expects KEY=VALUE text or a list of them, got {_show(overrides)}")
    out: dict[str, Any] = copy.deepcopy(dict(data))
    for text in overrides:
        if not isinstance(text, str):
            raise ConfigError(f"--set expects KEY=VALUE text (e.g. {_SET_EXAMPLE}), got {text!r}")
        keys, value = parse_override(text)
        _check_override_key(cls, keys)
        node = out
        for i, k in enumerate(keys[:-1]):
            child = node.setdefault(k, {})
            if not isinstance(child, dict):  # what the file (or an earlier --set) says is wrong
                where = ".".join(keys[: i + 1])
                raise ConfigError(f"{where} must be a table, got {_show(child)}")
            node = child
        _merge(node, keys[-1], value)
    return out


def _merge(node: dict[str, Any], key: str, value: Any) -> None:
    """``node[key] = value``, except that a table merges into the table already there."""
    old = node.get(key)
    if isinstance(value, dict) and isinstance(old, dict):
        for k, v in value.items():
            _merge(old, k, v)
    else:
        node[key] = value


def check_key(cls: type, key: str, *, where: str = "") -> None:
    """Raise the closest-key :class:`ConfigError` unless the dotted ``key`` is a path of the
    schema ``cls`` (``where`` is inserted after the key in the message, e.g. ``" in --set"``)."""
    _check_override_key(cls, key.split("."), where=where)


def _check_override_key(cls: type, keys: list[str], *, where: str = " in --set") -> None:
    """Raise the closest-key message if ``keys`` is not a path of the schema ``cls``."""
    tp: Any = cls
    for i, k in enumerate(keys):
        prefix = ".".join(keys[:i])
        sub = _dataclass_in(tp)
        if sub is not None:
            fields = {name: t for name, t, _ in _schema(sub)}
            if k not in fields:
                raise _unknown_key(sub, prefix, k, where=where)
            tp = fields[k]
        elif tp is Any:
            return
        elif typing.get_origin(tp) is dict:
            tp = typing.get_args(tp)[1] if typing.get_args(tp) else Any
        else:
            raise ConfigError(
                f"unknown key '{'.'.join(keys)}'{where}; '{prefix}' is {_describe(tp)}, not a table"
            )
