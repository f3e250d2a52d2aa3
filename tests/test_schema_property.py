"""Property tests over the whole scenario schema: a scenario either fails to load with one line
naming the key, or it runs (a 1-period run) to the end, at worst with a recorded divergence.

The keys and their ranges come from the schema itself (:mod:`schema_strategies`): every leaf of
:class:`wiping.config.scenario.Scenario` can be drawn, with values in and out of range, at the ends
of
the range, NaN, ±inf, huge and tiny numbers, and wrong types, set with ``--set KEY=VALUE`` text on
a bundled scenario as the command line does.
"""

from __future__ import annotations

import math
import re
import warnings
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, currently_in_test_context, event, given, settings
from hypothesis import strategies as st
from schema_strategies import (
    GARBAGE,
    Leaf,
    all_keys,
    any_value,
    dotted,
    leaves,
    minimal_element,
    probe_range,
    sections,
    toml_value,
    tuple_size,
    valid_value,
)

from wiping.app.experiment import run_method
from wiping.config.io import from_mapping, load_toml, to_mapping
from wiping.config.load import bundled_scenarios, load_scenario
from wiping.config.scenario import Scenario
from wiping.errors import ConfigError
from wiping.runner.stages import SETTLE_S
from wiping.util.atomic import dumps_json

BASES = sorted(bundled_scenarios())
LEAVES = leaves()
KEYS = all_keys()
_PART = r"[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])?"
_LEADING_KEY = re.compile(rf"^({_PART}(?:\.{_PART})*)(?: must |: |, | is )")
_MISSING = re.compile(r"^missing key '([^']+)'$")
_UNKNOWN = re.compile(r"^unknown key '([^']+)'")
_REASON = re.compile(r" at t = (\d+\.\d{3}) s$| during the [a-z-]+ stage$")


@st.composite
def scenario_sets(
    draw: st.DrawFn, value: Any, max_keys: int, garbage_sections: int = 4
) -> tuple[str, list[str], list[str]]:
    """A bundled scenario, ``--set`` texts for 1..max_keys drawn keys, and those keys; one time
    in ten also a whole section, an inline table or (one time in ``garbage_sections``) not."""
    base = draw(st.sampled_from(BASES))
    chosen: list[Leaf] = draw(
        st.lists(st.sampled_from(LEAVES), min_size=1, max_size=max_keys, unique_by=id)
    )
    sets, keys = [], []
    for leaf in chosen:
        v = draw(value(leaf))
        if v is None:  # TOML has no null: leaving the key out is what a file can say
            continue
        sets.append(f"{leaf.key}={toml_value(v)}")
        keys.append(leaf.key)
    if draw(st.integers(0, 9)) == 0:  # a whole section: not a table, or an inline table
        section = draw(st.sampled_from(sections()))
        inside = [x for x in LEAVES if x.path[: len(section)] == section]
        table = st.fixed_dictionaries(
            {}, optional={dotted(x.path[len(section) :]): value(x) for x in inside[:6]}
        ).map(lambda d: {k: v for k, v in d.items() if v is not None and "." not in k})
        wrong = draw(st.integers(1, garbage_sections)) == 1
        sets.append(f"{dotted(section)}={toml_value(draw(GARBAGE if wrong else table))}")
        keys.append(dotted(section))
    return base, sets, keys


def check_message(message: str, changed: list[str]) -> None:
    """One line, starting with a scenario key (or ``missing key '<key>'``), naming a changed key
    (at least its last component)."""
    assert "\n" not in message, message
    if m := _UNKNOWN.match(message):  # a table drawn with a key it does not have
        key = re.sub(r"\[\d+\]", "", m[1]).rpartition(".")[0]
        assert key in KEYS, message
        return
    m = _LEADING_KEY.match(message) or _MISSING.match(message)
    assert m is not None, f"message does not start with a key: {message!r}"
    key = re.sub(r"\[\d+\]", "", m[1])
    assert key in KEYS, f"{key!r} is not a scenario key: {message!r}"
    names = {k.rsplit(".", 1)[-1] for k in changed} | set(changed)
    assert any(n in message for n in names), f"{message!r} names none of {changed}"


def load(base: str, sets: list[str]) -> Scenario | None:
    """The scenario, or ``None`` after checking the one-line error; no warning either way."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            sc = load_scenario(base, sets)
        except ConfigError as exc:
            check_message(str(exc), [s.split("=", 1)[0] for s in sets])
            if currently_in_test_context():
                event("refused with one line")
            return None
    assert from_mapping(Scenario, to_mapping(sc)) == sc
    return sc


@settings(max_examples=1500, deadline=None, derandomize=True, database=None)
@given(example=scenario_sets(lambda leaf: st.one_of(any_value(leaf), valid_value(leaf)), 4))
def test_any_value_of_any_key_loads_or_fails_with_one_line_naming_the_key(
    example: tuple[str, list[str], list[str]],
) -> None:
    base, sets, _ = example
    load(base, sets)


def physics_steps(sc: Scenario, settle_s: float = SETTLE_S) -> float:
    """Physics steps of a run: settle, warm-up or demonstration, the periods."""
    demo = sc.task.demo_periods if sc.task.demo == "online" else 1
    return (settle_s + (demo + sc.task.periods) * sc.task.period_s) * sc.control.physics_hz


RUN_EXAMPLES = 40


@settings(
    max_examples=RUN_EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[
        HealthCheck.function_scoped_fixture,
        HealthCheck.too_slow,
        HealthCheck.filter_too_much,
    ],
)
@given(example=scenario_sets(valid_value, 4, garbage_sections=20), data=st.data())
def test_a_scenario_that_loads_runs_to_the_end_or_records_a_divergence(
    example: tuple[str, list[str], list[str]],
    data: st.DataObject,
    capfd: pytest.CaptureFixture[str],
) -> None:
    base, sets, _ = example
    sc = load(base, [*sets, "task.periods=1", "task.demo_periods=1"])
    if sc is None:
        return
    assume(physics_steps(sc) <= 60_000)  # about a second of wall time
    status = check_run(sc, data.draw(st.sampled_from(sc.methods)), capfd)
    event(f"ran: {status}")


def check_run(sc: Scenario, method: str, capfd: pytest.CaptureFixture[str]) -> str:
    """Run ``method`` of ``sc``: it ends, ok or with a recorded divergence (or the joint-speed
    monitor's stop) on the run's clock, without an exception, a warning, or anything printed
    (MuJoCo's own warnings included)."""
    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = run_method(sc, method)
    out, err = capfd.readouterr()
    assert not caught, [str(w.message) for w in caught]
    assert err == "" and out == ""
    assert result.status in ("ok", "diverged", "joint_speed_limit")
    if result.status != "ok":  # diverged, or stopped by the joint-speed monitor: on its clock
        m = _REASON.search(result.reason or "")
        assert m is not None, result.reason
        t = result.series["t"]
        if m[1] is not None and t.size:
            assert t[0] - 1e-9 <= float(m[1]) <= t[-1] + 1.0 / sc.control.task_hz + 1e-9
    else:
        assert result.reason is None
        assert np.all(np.isfinite(result.series["tool_pos"]))
    dumps_json(result.summary())
    return result.status


# ------------------------------------------- every key at both ends of its range, each run


def _flat_keys(data: Any, prefix: str = "") -> list[str]:
    """The dotted keys a scenario file sets (list-of-table keys without the index)."""
    if isinstance(data, list) and data and all(isinstance(x, dict) for x in data):
        return [k for x in data for k in _flat_keys(x, prefix)]
    if not isinstance(data, dict):
        return [prefix]
    return [k for name, v in data.items() for k in _flat_keys(v, f"{prefix}{name}.")]


def base_for(key: str) -> str:
    """The bundled scenario that sets the most keys nearest to ``key`` (the one where it matters:
    ``surface.wavelength_m`` on the sinusoidal table, ``coaching.pushes.*`` with pushes); ties go
    to the one with the most methods, then by name."""
    parts = key.split(".")

    def score(name: str) -> tuple[int, int, int]:
        data = load_toml(bundled_scenarios()[name])
        keys = _flat_keys(data)
        for depth in range(len(parts) - 1, 0, -1):
            prefix = ".".join(parts[:depth]) + "."
            n = sum(k.startswith(prefix) for k in keys)
            if n:
                return depth, n, len(data.get("methods", []))
        return 0, 0, len(data.get("methods", []))

    return max(BASES, key=score)


def edges() -> list[tuple[str, str]]:
    """``(key, TOML value)`` for both ends of every numeric key's range (just inside an open end;
    ±1e300 for an unbounded one), from the schema's own range messages."""
    out = []
    for leaf in LEAVES:
        for key, sub, container in [(leaf.key, leaf, ())] + [
            (f"{leaf.key}.{e.key}", e, leaf.path) for e in leaf.element
        ]:
            size = tuple_size(sub.tp)
            if sub.tp not in (int, float, float | None) and size is None:
                continue
            r = probe_range(sub, container)
            if sub.tp is int:
                ends = [r.lo if math.isfinite(r.lo) else -(10**9), r.hi if r.hi < 10**9 else 10**9]
            else:
                lo = math.nextafter(r.lo, math.inf) if r.lo_open else r.lo
                hi = math.nextafter(r.hi, -math.inf) if r.hi_open else r.hi
                ends = [lo if math.isfinite(lo) else -1e300, hi if math.isfinite(hi) else 1e300]
            for end in ends:
                value: Any = int(end) if sub.tp is int else end
                if size is not None:
                    value = [value, *list(sub.default)[1:]]
                out.append((key, toml_value(value)))
    return out


def edge_sets(key: str, value: str) -> list[str]:
    """``--set`` texts for ``key`` at ``value`` (a list-of-tables key as a one-element list)."""
    head, _, leaf = key.rpartition(".")
    owner = next((x for x in LEAVES if x.key == head and x.element), None)
    if owner is None:
        return [f"{key}={value}"]
    element = {**minimal_element(owner), leaf: "@"}
    text = toml_value(element).replace('"@"', value)
    return [f"{head}=[{text}]"]


SHORT_RUN = ["task.periods=1", "task.demo_periods=1", "task.period_s=0.2"]


@pytest.mark.parametrize(("key", "value"), edges(), ids=lambda x: str(x)[:40])
def test_every_key_at_each_end_of_its_range_loads_and_runs(
    key: str, value: str, capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The ends of a range are where a part breaks: every one is loaded and run (briefly: one
    0.2 s period after a 0.2 s settle, where the key is not one of those)."""
    import wiping.runner.stages as stages

    monkeypatch.setattr(stages, "SETTLE_S", 0.2)
    base, sets = base_for(key), edge_sets(key, value)
    short = [s for s in SHORT_RUN if s.split("=")[0] != key]
    sc = load(base, [*sets, *short]) or load(base, [*sets, *short[:-1]])
    if sc is None:  # refused with one line naming the key (checked by load)
        return
    if physics_steps(sc, stages.SETTLE_S) > 30_000:
        pytest.skip("too long a run for this test (the load is checked)")
    methods = [m for m in sc.methods if m in key] or sc.methods
    check_run(sc, methods[0], capfd)
