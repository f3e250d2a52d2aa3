"""Hypothesis strategies for the whole scenario schema, generated from the schema itself.

The leaves (every key a scenario file can set) come from walking the dataclasses with
:func:`dataclasses.fields` and :func:`typing.get_type_hints`, as :mod:`wiping.config.io` does; a
``list[SomeDataclass]`` field (``coaching.pushes``) is one leaf whose elements are tables of that
dataclass's leaves. Each leaf's valid range is not written here either: it is *probed* from the
schema's own messages (a value of 1e300 and -1e300 gives ``... must be in [lo, hi], got ...``),
and so are the choices of string fields (a bogus string gives ``... must be one of 'a', 'b'``).

Values are drawn in two flavours: :func:`any_value` (anything: in range, at and just beyond the
range's ends, NaN, ±inf, huge and tiny numbers, wrong types) and :func:`valid_value` (mostly in
range, often at its ends, sometimes anything). :func:`toml_value` writes a value as the TOML text
of a ``--set KEY=VALUE``.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import json
import math
import re
import typing
from dataclasses import dataclass
from typing import Any, Literal

from hypothesis import strategies as st

from wiping.config.io import _dataclass_in, _is_union, from_mapping
from wiping.config.scenario import Scenario
from wiping.errors import ConfigError

Path = tuple[str | int, ...]
"""A key as tokens: field names, and list indices for elements of a list of tables."""


@dataclass(frozen=True, eq=False)
class Leaf:
    """One settable key of the schema.

    Attributes:
        path: the key's tokens from the scenario's top level.
        tp: its annotated type.
        default: its default (``dataclasses.MISSING`` for a required field).
        element: for a ``list[<dataclass>]`` field, the element's leaves (paths relative to it).
    """

    path: Path
    tp: Any
    default: Any
    element: tuple[Leaf, ...] = ()

    @property
    def key(self) -> str:
        """The dotted key, as ``--set`` and the messages write it."""
        return dotted(self.path)


def dotted(path: Path) -> str:
    out = ""
    for tok in path:
        out += f"[{tok}]" if isinstance(tok, int) else (f".{tok}" if out else tok)
    return out


def _default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


@functools.cache
def leaves(cls: type = Scenario, prefix: Path = ()) -> tuple[Leaf, ...]:
    """Every leaf key under dataclass ``cls`` (nested and optional dataclasses walked through)."""
    hints = typing.get_type_hints(cls)
    out: list[Leaf] = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        tp, path = hints[f.name], (*prefix, f.name)
        sub = _dataclass_in(tp)
        if sub is not None:
            out.extend(leaves(sub, path))
            continue
        if typing.get_origin(tp) is list:
            (item,) = typing.get_args(tp)
            if _dataclass_in(item) is not None:
                out.append(Leaf(path, tp, _default(f), leaves(item)))
                continue
        out.append(Leaf(path, tp, _default(f)))
    return tuple(out)


@functools.cache
def sections(cls: type = Scenario, prefix: Path = ()) -> tuple[Path, ...]:
    """The paths of every nested table (a ``[section]`` of the file)."""
    hints = typing.get_type_hints(cls)
    out: list[Path] = []
    for f in dataclasses.fields(cls):
        sub = _dataclass_in(hints[f.name])
        if sub is not None:
            out.append((*prefix, f.name))
            out.extend(sections(sub, (*prefix, f.name)))
    return tuple(out)


def all_keys() -> frozenset[str]:
    """Every dotted key of the schema, list indices removed (``coaching.pushes.period``)."""
    keys: set[str] = {dotted(p) for p in sections()}
    for leaf in leaves():
        keys.add(leaf.key)
        keys.update(f"{leaf.key}.{e.key}" for e in leaf.element)
    return frozenset(keys)


# ----------------------------------------------------------------------------------- editing


def set_in(data: dict[str, Any], path: Path, value: Any) -> dict[str, Any]:
    """``data`` (a copy) with ``value`` at ``path``, creating tables on the way."""
    out = copy.deepcopy(data)
    node: Any = out
    for tok in path[:-1]:
        if isinstance(node, list):
            node = node[typing.cast(int, tok)]
            continue
        child = node.get(tok)
        if not isinstance(child, (dict, list)):
            child = {}
            node[tok] = child
        node = child
    node[path[-1]] = value
    return out


# ------------------------------------------------------------------------- probing the schema

_RANGE = re.compile(r"must be in ([\[(])(.+), (.+?)([\])]), got")
_BOUND = re.compile(r"must be (>=|>) (\S+), got")
_UPPER = re.compile(r"must be (<=|<) (\S+?),? ")
_CHOICES = re.compile(r"must be one of (.+), got")
_NUM = re.compile(r"[-+]?(?:\d+\.?\d*(?:e[-+]?\d+)?|inf)")


@dataclass(frozen=True)
class Range:
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False


def _number(text: str) -> float:
    found = _NUM.findall(text)
    return float(found[-1]) if found else math.nan


def _message(base: dict[str, Any], path: Path, value: Any) -> str:
    try:
        from_mapping(Scenario, set_in(base, path, value))
    except ConfigError as exc:
        return str(exc)
    return ""


def _probe_base(leaf: Leaf, container: Path) -> tuple[dict[str, Any], Path]:
    """A valid scenario mapping and the path at which ``leaf`` sits in it (list elements get a
    one-element list of a valid element table)."""
    if not container:
        return {}, leaf.path
    owner = next(x for x in leaves() if x.path == container)
    return set_in({}, container, [minimal_element(owner)]), (*container, 0, *leaf.path)


@functools.cache
def minimal_element(owner: Leaf) -> dict[str, Any]:
    """The smallest valid element table of a list-of-tables leaf (its required keys set)."""
    elem: dict[str, Any] = {}
    for e in owner.element:
        if e.default is dataclasses.MISSING:
            for candidate in (1, 0, 1.0, "", True):
                trial = {**elem, str(e.path[-1]): candidate}
                if _message({}, owner.path, [trial]) == "":
                    elem = trial
                    break
    return elem


@functools.cache
def probe_range(leaf: Leaf, container: Path = ()) -> Range:
    """The valid range of a numeric leaf, read from the schema's own range messages."""
    base, path = _probe_base(leaf, container)
    size = tuple_size(leaf.tp)
    lo, hi, lo_open, hi_open = -math.inf, math.inf, False, False
    probes: tuple[float, ...] = (2**200, -(2**200)) if leaf.tp is int else (1e300, -1e300)
    for probe in probes:
        value: Any = probe
        if size is not None:
            value = [probe if i == 0 else d for i, d in enumerate(leaf.default)]
        msg = _message(base, path, value)
        if m := _RANGE.search(msg):
            lo, hi = _number(m[2]), _number(m[3])
            lo_open, hi_open = m[1] == "(", m[4] == ")"
            break
        if m := _BOUND.search(msg):
            lo, lo_open = _number(m[2]), m[1] == ">"
        elif m := _UPPER.search(msg):
            hi, hi_open = _number(m[2]), m[1] == "<"
    return Range(lo, hi, lo_open, hi_open)


@functools.cache
def probe_choices(leaf: Leaf, container: Path = ()) -> tuple[str, ...]:
    """The valid strings of a string leaf, from its ``must be one of ...`` message (or none)."""
    base, path = _probe_base(leaf, container)
    value: Any = "\x01bogus"
    if typing.get_origin(leaf.tp) is list:
        value = [value]
    m = _CHOICES.search(_message(base, path, value))
    return tuple(re.findall(r"'([^']*)'", m[1])) if m else ()


def tuple_size(tp: Any) -> int | None:
    if typing.get_origin(tp) is tuple:
        args = typing.get_args(tp)
        if not (len(args) == 2 and args[1] is Ellipsis):
            return len(args)
    return None


# --------------------------------------------------------------------------------- strategies

GARBAGE = st.one_of(
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12),
    st.booleans(),
    st.just([1.0, 2.0]),
    st.just({"x": 1}),
    st.integers(-(2**70), 2**70),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0]),
)
"""Anything at all: wrong types and special numbers."""


def _float_in(r: Range, default: Any, valid_only: bool) -> st.SearchStrategy[float]:
    lo = r.lo if not r.lo_open else math.nextafter(r.lo, math.inf)
    hi = r.hi if not r.hi_open else math.nextafter(r.hi, -math.inf)
    options: list[st.SearchStrategy[float]] = []
    if math.isfinite(lo):
        options.append(st.just(lo))
    if math.isfinite(hi):
        options.append(st.just(hi))
    if math.isfinite(lo) and math.isfinite(hi) and lo < hi:
        options.append(st.floats(lo, hi))
        step = 10.0 ** math.floor(math.log10(hi - lo)) / 10.0  # round numbers: 0.2, 1.5, 300
        first, last = math.ceil(lo / step), math.floor(hi / step)
        if first <= last:
            options.append(st.integers(first, last).map(lambda k: round(k * step, 12)))
        if lo >= 0 and hi > 0:
            bottom = max(lo, hi * 1e-6)
            logs = st.floats(math.log(bottom), math.log(hi))
            options.append(logs.map(lambda v: min(max(math.exp(v), lo), hi)))
    if isinstance(default, (int, float)) and not isinstance(default, bool):
        d = float(default)
        factors = st.sampled_from([0.1, 0.25, 0.5, 0.8, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 10.0])
        options.append(
            factors.map(lambda k: min(max(d * k, lo), hi))
            if d != 0
            else st.floats(max(lo, -1.0), min(hi, 1.0))
        )
    if not math.isfinite(lo) or not math.isfinite(hi):  # an open end: big but finite values
        options.append(st.floats(max(lo, -1e6), min(hi, 1e6)))
        options.append(st.sampled_from([v for v in (1e30, 1e300, -1e30) if lo <= v <= hi] or [0.0]))
    valid = st.one_of(options) if options else st.floats(allow_nan=False)
    if valid_only:
        return valid
    beyond = []
    if math.isfinite(r.lo):
        beyond += [r.lo, r.lo - max(abs(r.lo), 1.0) * 1e-3, math.nextafter(r.lo, -math.inf)]
    if math.isfinite(r.hi):
        beyond += [r.hi, r.hi * 1.001 + 1e-12, math.nextafter(r.hi, math.inf)]
    return st.one_of(valid, st.sampled_from(beyond or [0.0]), st.floats())


def _int_in(r: Range, default: Any, valid_only: bool) -> st.SearchStrategy[int]:
    lo = -(2**40) if not math.isfinite(r.lo) else math.ceil(r.lo + (1 if r.lo_open else 0))
    hi = 2**40 if not math.isfinite(r.hi) else math.floor(r.hi - (1 if r.hi_open else 0))
    options: list[st.SearchStrategy[int]] = [st.just(lo), st.integers(lo, min(hi, lo + 5))]
    if hi < 2**40:
        options.append(st.just(hi))
    if isinstance(default, int) and not isinstance(default, bool):
        options.append(st.integers(max(lo, default - 3), min(hi, default + 3)))
    options.append(st.integers(lo, hi))
    valid = st.one_of(options)
    if valid_only:
        return valid
    beyond = st.sampled_from([lo - 1, hi + 1, -(2**63), 2**63, 10**30, 0, -1])
    as_float = valid.map(float)  # 2.0 for an integer key
    return st.one_of(valid, beyond, as_float)


def value_of(
    leaf: Leaf, valid_only: bool, container: Path = (), tp: Any = None, default: Any = None
) -> st.SearchStrategy[Any]:
    """A value for ``leaf`` (or for its type ``tp`` with ``default``, for tuple elements)."""
    tp = leaf.tp if tp is None else tp
    default = leaf.default if default is None else default
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    garbage = st.nothing() if valid_only else GARBAGE
    if _is_union(tp):
        options = [a for a in args if a is not type(None)]
        parts = [value_of(leaf, valid_only, container, a, default) for a in options]
        if type(None) in args:
            parts.append(st.none())
        return st.one_of(parts)
    if origin is Literal:
        return st.one_of(st.sampled_from(args), garbage)
    if tp is bool:
        return st.one_of(st.booleans(), garbage)
    if tp is str:
        choices = probe_choices(leaf, container)
        if choices:
            return st.one_of(st.sampled_from(choices), garbage)
        text = st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=120)
        name_like = st.from_regex(r"\A[A-Za-z0-9][A-Za-z0-9_.-]{0,20}\Z")
        same = st.just(default) if isinstance(default, str) else st.nothing()
        return st.one_of(same, name_like, garbage if valid_only else text)
    if tp is float:
        return st.one_of(_float_in(probe_range(leaf, container), default, valid_only), garbage)
    if tp is int:
        return st.one_of(_int_in(probe_range(leaf, container), default, valid_only), garbage)
    size = tuple_size(tp)
    if size is not None:
        elems = [
            st.one_of(st.just(d), _float_in(probe_range(leaf, container), d, valid_only))
            for d in default
        ]
        wrong = st.lists(st.floats(), max_size=size + 2) if not valid_only else st.nothing()
        unit = (
            _unit_vector() if math.isclose(math.fsum(d * d for d in default), 1.0) else st.nothing()
        )
        return st.one_of(st.tuples(*elems).map(list), unit, wrong, garbage)
    if origin is list and leaf.element:
        owner = leaf
        base = minimal_element(owner)
        element = st.fixed_dictionaries(
            {},
            optional={str(e.path[-1]): value_of(e, valid_only, owner.path) for e in owner.element},
        ).map(lambda d: {**base, **d})
        return st.one_of(st.lists(element, max_size=3), garbage)
    if origin is list:
        (item,) = args
        choices = probe_choices(leaf, container)
        items = st.sampled_from(choices) if choices else value_of(leaf, valid_only, container, item)
        return st.one_of(st.lists(items, min_size=1, max_size=3, unique=True), garbage)
    raise TypeError(f"no strategy for {leaf.key}: {tp!r}")


def _unit_vector() -> st.SearchStrategy[list[float]]:
    return st.sampled_from(
        [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [0.6, 0.0, -0.8]]
    )


def any_value(leaf: Leaf) -> st.SearchStrategy[Any]:
    """Anything for ``leaf``: in range, at and beyond its ends, special numbers, wrong types."""
    return value_of(leaf, valid_only=False)


def valid_value(leaf: Leaf) -> st.SearchStrategy[Any]:
    """Mostly in range (often at the ends); one draw in twenty is anything."""
    valid, anything = value_of(leaf, valid_only=True), any_value(leaf)
    return st.integers(0, 19).flatmap(lambda i: anything if i == 0 else valid)


# ------------------------------------------------------------------------------------ TOML text


def toml_value(value: Any) -> str:
    """``value`` as a TOML value (the right-hand side of ``--set KEY=VALUE``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=True)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    if value is None:  # TOML has no null: the closest a user can write is leaving the key out
        raise ValueError("None has no TOML form")
    raise TypeError(f"no TOML form for {value!r}")
