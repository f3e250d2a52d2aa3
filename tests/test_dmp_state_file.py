"""DMP state files: exact round trips; every malformed file or state is a StateFileError."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import re
import warnings
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from dmp_demo import learned_state as _state
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import wiping.dmp.state_file as state_module
import wiping.util.atomic
from wiping import ConfigError, StateFileError
from wiping.dmp import (
    SCHEMA_VERSION,
    AdaptiveFrequencyOscillator,
    AFOParams,
    DMPParams,
    DMPState,
    PeriodicDMP,
    read_state,
    write_state,
)

ARRAYS = ("goal", "y", "z", "weights", "P")


def _assert_same(a: DMPState, b: DMPState) -> None:
    assert a.params == b.params
    assert a.amplitude == b.amplitude
    assert a.modes == b.modes
    assert a.phase_source == b.phase_source
    assert a.schema_version == b.schema_version
    for name in ("goal", "y", "z", "weights", "P"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("suffix", [".npz", ".json", ".state"])
def test_round_trip_is_exact(tmp_path: Path, suffix: str) -> None:
    state = _state()
    path = write_state(state, tmp_path / f"dmp{suffix}")
    assert path.exists()
    _assert_same(read_state(path), state)
    if suffix == ".json":
        assert json.loads(path.read_text())["schema_version"] == SCHEMA_VERSION


def _write_raw(state: DMPState, path: Path, **changes: Any) -> Path:
    """Write ``state`` as write_state would, with ``changes`` to its entries (unchecked)."""
    d = state.to_dict()
    d.update(changes)
    if path.suffix == ".json":
        path.write_text(json.dumps(d))
    else:
        arrays = {n: np.asarray(d.pop(n), dtype=float) for n in ARRAYS}
        np.savez(path, meta=np.array(json.dumps(d)), **arrays)
    return path


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_other_schema_version(tmp_path: Path, suffix: str) -> None:
    path = _write_raw(_state(), tmp_path / f"s{suffix}", schema_version=3)
    expected = (
        "schema_version 3 is not supported "
        f"(this version of wiping reads schema_version 1, {SCHEMA_VERSION})"
    )
    with pytest.raises(StateFileError) as info:
        read_state(path)
    assert str(info.value) == f"DMP state file {path}: {expected}"
    other = tmp_path / f"w{suffix}"
    with pytest.raises(StateFileError) as info:  # nor is such a state written
        write_state(dataclasses.replace(_state(), schema_version=3), other)
    assert str(info.value) == f"DMP state file {other}: {expected}"
    assert not other.exists()


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_version_1_files_are_read(tmp_path: Path, suffix: str) -> None:
    """Version 1 carried ``n_dofs`` among the params; it is the goal's length now."""
    state = _state()
    path = write_state(dataclasses.replace(state, schema_version=1), tmp_path / f"s{suffix}")
    text = path.read_text() if suffix == ".json" else None
    if text is not None:  # add the old key as version 1 wrote it
        path.write_text(text.replace('"params": {', '"params": {"n_dofs": 3, ', 1))
    back = read_state(path)
    assert back.n_dofs == 3
    np.testing.assert_array_equal(back.weights, state.weights)


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_shapes_that_do_not_fit(tmp_path: Path, suffix: str) -> None:
    good = _state()
    expected = "weights has shape (3, 24), expected (3, 25) for n_dofs=3, n_kernels=25"
    path = _write_raw(good, tmp_path / f"s{suffix}", weights=good.weights[:, :24].tolist())
    with pytest.raises(StateFileError) as info:
        read_state(path)
    assert str(info.value) == f"DMP state file {path}: {expected}"
    other = tmp_path / f"w{suffix}"
    with pytest.raises(StateFileError) as info:
        write_state(dataclasses.replace(good, weights=good.weights[:, :24]), other)
    assert str(info.value) == f"DMP state file {other}: {expected}"
    path = _write_raw(good, tmp_path / f"m{suffix}", modes=["learn", "learn"])
    with pytest.raises(StateFileError) as info:
        read_state(path)
    assert str(info.value) == f"DMP state file {path}: modes has 2 entries, expected 3"


def test_broken_files(tmp_path: Path) -> None:
    missing = tmp_path / "nope.npz"
    with pytest.raises(StateFileError, match=r"^DMP state file .*nope.npz: cannot read: "):
        read_state(missing)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file")
    with pytest.raises(StateFileError, match=r"^DMP state file .*junk.npz: not a DMP state file"):
        read_state(junk)
    text = tmp_path / "bad.json"
    text.write_text("{")
    with pytest.raises(StateFileError, match=r"^DMP state file .*bad.json: not valid JSON"):
        read_state(text)
    d = _state().to_dict()
    del d["P"]
    text.write_text(json.dumps(d))
    with pytest.raises(StateFileError) as info:
        read_state(text)
    assert str(info.value) == f"DMP state file {text}: missing entries ['P']"
    d = _state().to_dict()
    d["params"]["n_kernels"] = 1
    text.write_text(json.dumps(d))
    with pytest.raises(StateFileError) as info:
        read_state(text)
    assert str(info.value) == (
        f"DMP state file {text}: invalid params: n_kernels must be in [2, 500], got 1"
    )
    d = _state().to_dict()
    d["modes"][1] = "frozen"
    text.write_text(json.dumps(d))
    with pytest.raises(StateFileError) as info:
        read_state(text)
    assert str(info.value) == f"DMP state file {text}: unknown mode 'frozen'"


def test_load_names_a_bad_phase_source(tmp_path: Path) -> None:
    d = _state().to_dict()
    d["phase_source"]["kind"] = "hopf"
    path = tmp_path / "s.json"
    path.write_text(json.dumps(d))
    with pytest.raises(StateFileError) as info:
        PeriodicDMP.load(path)
    assert str(info.value) == (
        f"DMP state file {path}: invalid phase source: kind must be one of 'constant', 'afo', "
        "got 'hopf'"
    )


def test_write_is_atomic(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "s.npz"
    write_state(_state(), path)
    write_state(_state(2, 5), path)  # replaced in one move
    assert read_state(path).n_dofs == 2
    assert sorted(p.name for p in path.parent.iterdir()) == ["s.npz"]


# ------------------------------------------------------------------ malformed files
# Every malformed file raises StateFileError("DMP state file <path>: <what is wrong>"), one
# line; nothing else escapes read_state. The tables mutate a valid state (3 DOFs, 25
# kernels, an adaptive oscillator as phase source) and give the expected <what is wrong>.

Mutate = Callable[[dict[str, Any]], None]


def _set(*keys: str | int, value: object) -> Mutate:
    """Set the value at a key path (mapping keys and list indices)."""

    def mutate(d: dict[str, Any]) -> None:
        node: Any = d
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value

    return mutate


def _del(*keys: str) -> Mutate:
    def mutate(d: dict[str, Any]) -> None:
        node: Any = d
        for k in keys[:-1]:
            node = node[k]
        del node[keys[-1]]

    return mutate


def _refusal(path: Path) -> str:
    with pytest.raises(StateFileError) as info:
        read_state(path)
    message = str(info.value)
    assert "\n" not in message
    return message


LIMITS = "[-4611686018427387904, 4611686018427387904]"
BAD_JSON_FIELDS = [
    # top level
    ("sv-bool", _set("schema_version", value=True), "schema_version must be an integer, got True"),
    ("sv-float", _set("schema_version", value=2.0), "schema_version must be an integer, got 2.0"),
    ("sv-str", _set("schema_version", value="2"), "schema_version must be an integer, got '2'"),
    ("sv-missing", _del("schema_version"), "missing entries ['schema_version']"),
    ("unknown-entry", _set("colour", value=1), "unknown entries ['colour']"),
    # params
    ("params-str", _set("params", value="ab"), "params must be a mapping, got 'ab'"),
    (
        "params-list",
        _set("params", value=[1, 2]),
        "params must be a mapping, got a list of 2 items",
    ),
    (
        "param-str",
        _set("params", "alpha_z", value="8"),
        "invalid params: alpha_z must be a number, got '8'",
    ),
    (
        "param-bool",
        _set("params", "forgetting", value=True),
        "invalid params: forgetting must be a number, got True",
    ),
    (
        "param-int-as-float",
        _set("params", "n_kernels", value=25.0),
        "invalid params: n_kernels must be an integer, got 25.0",
    ),
    (
        "param-int-bool",
        _set("params", "n_kernels", value=True),
        "invalid params: n_kernels must be an integer, got True",
    ),
    (
        "param-null",
        _set("params", "p_init", value=None),
        "invalid params: p_init must be a number, got None",
    ),
    (
        "param-choice-type",
        _set("params", "integrator", value=1),
        "invalid params: integrator must be a string, got 1",
    ),
    (
        "param-nan",
        _set("params", "alpha_z", value=math.nan),
        "invalid params: alpha_z must be finite, got nan",
    ),
    (
        "param-out-of-range",
        _set("params", "forgetting", value=1.5),
        "invalid params: forgetting must be in (0, 1], got 1.5",
    ),
    (
        "param-missing",
        _del("params", "forgetting"),
        "invalid params: missing entries ['forgetting']",
    ),
    (
        "param-unknown",
        _set("params", "n_dofs", value=3),
        "invalid params: DMPParams got unknown keys ['n_dofs']",
    ),
    # amplitude
    ("amp-str", _set("amplitude", value="x"), "amplitude must be a number, got 'x'"),
    ("amp-null", _set("amplitude", value=None), "amplitude must be a number, got None"),
    ("amp-list", _set("amplitude", value=[1]), "amplitude must be a number, got a list of 1 item"),
    ("amp-bool", _set("amplitude", value=True), "amplitude must be a number, got True"),
    ("amp-negative", _set("amplitude", value=-1), "amplitude must be finite and > 0, got -1.0"),
    ("amp-nan", _set("amplitude", value=math.nan), "amplitude must be finite and > 0, got nan"),
    ("amp-inf", _set("amplitude", value=math.inf), "amplitude must be finite and > 0, got inf"),
    ("amp-huge-int", _set("amplitude", value=10**400), "amplitude must be finite and > 0, got inf"),
    # modes
    ("modes-int", _set("modes", value=3), "modes must be a list of strings, got 3"),
    ("modes-str", _set("modes", value="lll"), "modes must be a list of strings, got 'lll'"),
    ("modes-entry", _set("modes", 0, value=1), "unknown mode 1"),
    ("modes-null", _set("modes", 2, value=None), "unknown mode None"),
    # arrays
    ("goal-str", _set("goal", value="x"), "goal is not an array of numbers"),
    ("goal-null", _set("goal", value=None), "goal is not an array of numbers"),
    ("goal-empty", _set("goal", value=[]), "goal must be a vector, got shape (0,)"),
    ("goal-scalar", _set("goal", value=0.5), "goal must be a vector, got shape ()"),
    (
        "goal-matrix",
        _set("goal", value=[[0.0, 0.1, 0.2]]),
        "goal must be a vector, got shape (1, 3)",
    ),
    ("weight-bool", _set("weights", 0, 3, value=True), "weights is not an array of numbers"),
    ("weight-str", _set("weights", 1, 0, value="1.5"), "weights is not an array of numbers"),
    ("weight-null", _set("weights", 2, 7, value=None), "weights is not an array of numbers"),
    ("weight-row", _set("weights", 2, value=[0.0] * 24), "weights is not an array of numbers"),
    ("weights-3d", _set("weights", value=[[[0.0]]]), "weights is not an array of numbers"),
    (
        "weights-flat",
        _set("weights", value=[0.0] * 75),
        "weights has shape (75,), expected (3, 25) for n_dofs=3, n_kernels=25",
    ),
    ("weight-nan", _set("weights", 0, 0, value=math.nan), "weights contains NaN or inf"),
    ("y-inf", _set("y", 1, value=-math.inf), "y contains NaN or inf"),
    ("z-huge-int", _set("z", 1, value=10**400), "z contains NaN or inf"),
    (
        "P-below-floor",
        _set("P", 1, 4, value=0.01),
        "P must be in [0.05, 1], got values in [0.01, 1]",
    ),
    # phase source
    ("src-str", _set("phase_source", value="x"), "phase_source must be a mapping, got 'x'"),
    (
        "src-kind",
        _set("phase_source", "kind", value="hopf"),
        "invalid phase source: kind must be one of 'constant', 'afo', got 'hopf'",
    ),
    (
        "src-kind-type",
        _set("phase_source", "kind", value=["afo"]),
        "invalid phase source: kind must be one of 'constant', 'afo', got a list of 1 item",
    ),
    (
        "src-missing",
        _del("phase_source", "omega"),
        "invalid phase source: missing entries ['omega']",
    ),
    (
        "src-unknown",
        _set("phase_source", "gain", value=1.0),
        "invalid phase source: unknown entries ['gain']",
    ),
    (
        "src-constant-with-afo-entries",
        _set("phase_source", "kind", value="constant"),
        "invalid phase source: unknown entries ['alpha', 'beta', 'params', 'primed']",
    ),
    (
        "src-phase-str",
        _set("phase_source", "phase", value="1"),
        "invalid phase source: phase must be a number, got '1'",
    ),
    (
        "src-phase-range",
        _set("phase_source", "phase", value=7.0),
        "invalid phase source: phase must be in [0, 2π), got 7",
    ),
    (
        "src-phase-nan",
        _set("phase_source", "phase", value=math.nan),
        "invalid phase source: phase must be finite, got nan",
    ),
    (
        "src-period-float",
        _set("phase_source", "period_index", value=1.5),
        "invalid phase source: period_index must be an integer, got 1.5",
    ),
    (
        "src-period-bool",
        _set("phase_source", "period_index", value=True),
        "invalid phase source: period_index must be an integer, got True",
    ),
    (
        "src-period-huge",
        _set("phase_source", "period_index", value=2**63),
        f"invalid phase source: period_index must be in {LIMITS}, got 9223372036854775808",
    ),
    (
        "src-omega-bool",
        _set("phase_source", "omega", value=True),
        "invalid phase source: omega must be a number, got True",
    ),
    (
        "src-omega-zero",
        _set("phase_source", "omega", value=0),
        "invalid phase source: omega must be > 0, got 0",
    ),
    (
        "src-omega-afo-bounds",
        _set("phase_source", "omega", value=1000.0),
        "invalid phase source: omega must be in [0.314159, 25.1327] (AFO bounds), got 1000",
    ),
    (
        "src-primed",
        _set("phase_source", "primed", value="no"),
        "invalid phase source: primed must be true or false, got 'no'",
    ),
    (
        "src-primed-int",
        _set("phase_source", "primed", value=1),
        "invalid phase source: primed must be true or false, got 1",
    ),
    (
        "src-alpha-str",
        _set("phase_source", "alpha", value="x"),
        "invalid phase source: alpha is not a list of numbers",
    ),
    (
        "src-alpha-bool",
        _set("phase_source", "alpha", 0, value=False),
        "invalid phase source: alpha is not a list of numbers",
    ),
    (
        "src-alpha-length",
        _set("phase_source", "alpha", value=[0.0, 0.0, 0.0]),
        "invalid phase source: alpha must have 2 elements, got 3",
    ),
    (
        "src-beta-nan",
        _set("phase_source", "beta", 1, value=math.nan),
        "invalid phase source: beta must be finite",
    ),
    (
        "afo-params-str",
        _set("phase_source", "params", value="ab"),
        "invalid phase source: params must be a mapping, got 'ab'",
    ),
    (
        "afo-param-bool",
        _set("phase_source", "params", "coupling", value=True),
        "invalid phase source: params.coupling must be a number, got True",
    ),
    (
        "afo-param-str",
        _set("phase_source", "params", "input_scale", value="1"),
        "invalid phase source: params.input_scale must be a number, got '1'",
    ),
    (
        "afo-param-int-as-float",
        _set("phase_source", "params", "n_harmonics", value=1.0),
        "invalid phase source: params.n_harmonics must be an integer, got 1.0",
    ),
    (
        "afo-param-negative",
        _set("phase_source", "params", "coupling", value=-1),
        "invalid phase source: coupling must be in (0, 10000], got -1",
    ),
    (
        "afo-param-order",
        _set("phase_source", "params", "omega_max", value=0.1),
        "invalid phase source: omega_max must be > omega_min (0.314159), got 0.1",
    ),
    (
        # a huge n_harmonics must not allocate its series: AFOParams bounds it
        "afo-param-huge-harmonics",
        _set("phase_source", "params", "n_harmonics", value=10**12),
        "invalid phase source: n_harmonics must be in [1, 50], got 1000000000000",
    ),
    (
        "afo-param-unknown",
        _set("phase_source", "params", "gain", value=1.0),
        "invalid phase source: params: unknown entries ['gain']",
    ),
    (
        "afo-param-missing",
        _del("phase_source", "params", "coupling"),
        "invalid phase source: params: missing entries ['coupling']",
    ),
]


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [pytest.param(m, e, id=i) for i, m, e in BAD_JSON_FIELDS],
)
def test_malformed_json_fields(tmp_path: Path, mutate: Mutate, expected: str) -> None:
    d = _state().to_dict()
    mutate(d)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(d))  # NaN and Infinity as Python's json writes them
    assert _refusal(path) == f"DMP state file {path}: {expected}"


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        pytest.param(_set("schema_version", value=True), BAD_JSON_FIELDS[0][2], id="sv-bool"),
        pytest.param(_set("params", value="ab"), "params must be a mapping, got 'ab'", id="params"),
        pytest.param(_set("modes", value=3), "modes must be a list of strings, got 3", id="modes"),
        pytest.param(_set("goal", value=[1.0]), "meta has unknown entries ['goal']", id="array"),
        pytest.param(
            _set("phase_source", "period_index", value=1.5),
            "invalid phase source: period_index must be an integer, got 1.5",
            id="phase-source",
        ),
    ],
)
def test_malformed_npz_meta(tmp_path: Path, mutate: Mutate, expected: str) -> None:
    entries = _npz_entries(_state())
    meta = json.loads(str(entries["meta"]))
    mutate(meta)
    entries["meta"] = np.array(json.dumps(meta))
    path = tmp_path / "s.npz"
    np.savez(path, **entries)
    assert _refusal(path) == f"DMP state file {path}: {expected}"


def _npz_entries(state: DMPState) -> dict[str, Any]:
    meta = {k: v for k, v in state.to_dict().items() if k not in ARRAYS}
    return {"meta": np.array(json.dumps(meta)), **{n: getattr(state, n) for n in ARRAYS}}


def _zip(path: Path, members: dict[str, bytes], compress: bool = False) -> None:
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(path, "w", method) as zf:
        for name, data in members.items():
            zf.writestr(name, data)


def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, arr, allow_pickle=True)
    return buf.getvalue()


def _members(state: DMPState) -> dict[str, bytes]:
    return {f"{k}.npy": _npy(np.asarray(v)) for k, v in _npz_entries(state).items()}


def test_malformed_npz_containers(tmp_path: Path) -> None:
    state = _state()
    where = f"DMP state file {tmp_path}"
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    assert _refusal(empty) == (
        f"{where}/empty.npz: not a DMP state file: not an .npz archive (File is not a zip file)"
    )
    plain = tmp_path / "plain.npz"
    with open(plain, "wb") as f:
        np.save(f, state.weights)
    assert _refusal(plain) == (
        f"{where}/plain.npz: not a DMP state file: not an .npz archive (File is not a zip file)"
    )
    good = tmp_path / "good.npz"
    write_state(state, good)
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good.read_bytes()[:-200])
    assert _refusal(cut) == (
        f"{where}/cut.npz: not a DMP state file: not an .npz archive (File is not a zip file)"
    )

    def refused(name: str, members: dict[str, bytes], compress: bool = False) -> str:
        path = tmp_path / name
        _zip(path, members, compress)
        return _refusal(path).removeprefix(f"{where}/{name}: ")

    m = _members(state)
    assert refused("extra.npz", {**m, "notes.npy": _npy(np.zeros(2))}) == (
        "unknown entries ['notes.npy']"
    )
    raw = {**m, "goal": m.pop("goal.npy")}
    assert refused("raw.npz", raw) == "unknown entries ['goal']"
    m = _members(state)
    del m["meta.npy"]
    assert refused("nometa.npz", m) == "missing entries ['meta']"
    m = _members(state)
    del m["P.npy"]
    assert refused("noP.npz", m) == "missing entries ['P']"

    def with_entry(name: str, value: bytes) -> dict[str, bytes]:
        return {**_members(state), name: value}

    assert refused("complex.npz", with_entry("weights.npy", _npy(state.weights + 0j))) == (
        "weights has dtype complex128, expected float64"
    )
    assert refused("int.npz", with_entry("goal.npy", _npy(np.arange(3, dtype=np.int64)))) == (
        "goal has dtype int64, expected float64"
    )
    obj = np.empty(3, dtype=object)
    obj[:] = [0.0, "a", None]
    assert refused("object.npz", with_entry("y.npy", _npy(obj))) == (
        "y is an object array (not allowed)"
    )
    record = np.zeros(3, dtype=[("a", "<f8")])
    assert refused("record.npz", with_entry("z.npy", _npy(record))) == (
        "z has dtype [('a', '<f8')], expected float64"
    )
    assert refused("meta-float.npz", with_entry("meta.npy", _npy(np.array(2.0)))) == (
        "meta is not a JSON string (dtype float64, shape ())"
    )
    assert refused("meta-list.npz", with_entry("meta.npy", _npy(np.array(["{}", "{}"])))) == (
        "meta is not a JSON string (dtype <U2, shape (2,))"
    )
    assert refused("meta-json.npz", with_entry("meta.npy", _npy(np.array("{")))) == (
        "meta is not valid JSON: Expecting property name enclosed in double quotes: "
        "line 1 column 2 (char 1)"
    )
    deep = "[" * 100_000 + "]" * 100_000
    assert refused("meta-deep.npz", with_entry("meta.npy", _npy(np.array(deep)))) == (
        "meta is not valid JSON: nested too deeply"
    )
    assert refused("meta-list-json.npz", with_entry("meta.npy", _npy(np.array("[]")))) == (
        "not a DMP state (expected a mapping)"
    )
    assert refused("not-npy.npz", with_entry("goal.npy", b"just bytes")) == (
        "goal is not a NumPy array: the magic string is not correct; expected "
        "b'\\x93NUMPY', got b'just b'"
    )
    short = _npy(state.goal)[:-8]
    assert refused("short.npz", with_entry("goal.npy", short)) == (
        "goal is not a NumPy array: expected 24 bytes of data, got 16"
    )


def test_duplicate_npz_entries(tmp_path: Path) -> None:
    path = tmp_path / "dup.npz"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # zipfile: "Duplicate name"
        with zipfile.ZipFile(path, "w") as zf:
            for name, data in _members(_state()).items():
                zf.writestr(name, data)
            zf.writestr("goal.npy", _npy(np.zeros(3)))
    assert _refusal(path) == f"DMP state file {path}: duplicate entries ['goal.npy']"


def test_huge_declared_array_is_refused_before_allocating(tmp_path: Path) -> None:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
    )
    path = tmp_path / "s.npz"
    _zip(path, {**_members(_state()), "goal.npy": buf.getvalue() + b"\0" * 24})
    assert _refusal(path) == (
        f"DMP state file {path}: goal is not a NumPy array: "
        "expected 8000000000000 bytes of data, got 24"
    )


@pytest.mark.parametrize("shape", [(0, 10**30), (0, 2**62, 2**62), (-1, 3), (2, -1)])
def test_impossible_npy_shapes(tmp_path: Path, shape: tuple[int, ...]) -> None:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": shape}
    )
    path = tmp_path / "s.npz"
    _zip(path, {**_members(_state()), "goal.npy": buf.getvalue()})
    assert _refusal(path) == (
        f"DMP state file {path}: goal is not a NumPy array: invalid shape {shape}"
    )


@pytest.mark.parametrize(
    ("descr", "shape"), [("<U0", ()), ("|V0", (3,)), ("<U0", (2**70,)), ("<f8", (0, 2**70))]
)
def test_zero_size_npy_entries(tmp_path: Path, descr: str, shape: tuple[int, ...]) -> None:
    """Found by the property test: np.frombuffer/reshape refused these with other errors."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": descr, "fortran_order": False, "shape": shape}
    )
    path = tmp_path / "s.npz"
    _zip(path, {**_members(_state()), "meta.npy": buf.getvalue()})
    expected = f"dtype {np.dtype(descr)} has size 0" if descr != "<f8" else f"invalid shape {shape}"
    assert _refusal(path) == f"DMP state file {path}: meta is not a NumPy array: {expected}"


def test_too_large_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    limit = state_module.MAX_STATE_BYTES
    assert limit == 64 * 2**20
    for name in ("big.json", "big.npz"):
        path = tmp_path / name
        with open(path, "wb") as f:
            f.truncate(limit + 1)  # sparse: costs no disk space
        assert _refusal(path) == (
            f"DMP state file {path}: too large ({limit + 1} bytes; the limit is {limit})"
        )
    # a small archive that unpacks to more than the limit (a zip bomb)
    monkeypatch.setattr(state_module, "MAX_STATE_BYTES", 100_000)
    path = tmp_path / "bomb.npz"
    _zip(path, {**_members(_state()), "notes.npy": b"\0" * 200_000}, compress=True)
    assert path.stat().st_size < 100_000
    assert _refusal(path) == (
        f"DMP state file {path}: too large when unpacked (more than 100000 bytes)"
    )


def test_malformed_json_files(tmp_path: Path) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    assert _refusal(deep) == f"DMP state file {deep}: not valid JSON: nested too deeply"
    deep.write_text('{"a": ' * 100_000 + "1" + "}" * 100_000)
    assert _refusal(deep) == f"DMP state file {deep}: not valid JSON: nested too deeply"
    digits = tmp_path / "digits.json"
    digits.write_text('{"amplitude": ' + "9" * 5000 + "}")
    assert _refusal(digits).startswith(
        f"DMP state file {digits}: not valid JSON: Exceeds the limit"
    )
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe{}")
    assert _refusal(binary) == (
        f"DMP state file {binary}: not valid JSON: 'utf-8' codec can't decode byte 0xff "
        "in position 0: invalid start byte"
    )
    array = tmp_path / "array.json"
    array.write_text("[1, 2]")
    assert _refusal(array) == f"DMP state file {array}: not a DMP state (expected a mapping)"


def test_not_a_regular_file(tmp_path: Path) -> None:
    folder = tmp_path / "folder.json"
    folder.mkdir()
    assert _refusal(folder) == f"DMP state file {folder}: not a regular file"
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)  # reading it would block forever
    assert _refusal(fifo) == f"DMP state file {fifo}: not a regular file"


def test_negative_period_index_is_a_valid_state(tmp_path: Path) -> None:
    """A DMP started at a negative phase counts negative periods (the phase sources' rule)."""
    dmp = PeriodicDMP(DMPParams(), [0.0], 1.0, phase=-20.0)
    assert dmp.period_index == -4
    path = tmp_path / "s.json"
    dmp.save(path)
    assert PeriodicDMP.load(path).period_index == -4


def test_the_phase_source_is_stored_in_canonical_form(tmp_path: Path) -> None:
    """Integers where floats are meant are read as floats: the state writes back the same."""
    d = _state().to_dict()
    d["amplitude"] = 1
    d["phase_source"]["params"]["coupling"] = 20
    d["phase_source"]["omega"] = 2
    path = tmp_path / "s.json"
    path.write_text(json.dumps(d))
    state = read_state(path)
    assert state.amplitude == 1.0 and type(state.amplitude) is float
    assert state.phase_source["omega"] == 2.0 and type(state.phase_source["omega"]) is float
    assert type(state.phase_source["params"]["coupling"]) is float
    again = read_state(write_state(state, tmp_path / "t.json"))
    _assert_same(again, state)


# ------------------------------------------------------------------ writing
def test_write_refuses_what_read_would_refuse(tmp_path: Path) -> None:
    good = _state()
    target = tmp_path / "s.npz"
    write_state(good, target)
    before = target.read_bytes()
    bad_weights = good.weights.copy()
    bad_weights[1, 2] = math.nan
    cases = [
        (dataclasses.replace(good, weights=bad_weights), "weights contains NaN or inf"),
        (
            dataclasses.replace(good, weights=good.weights + 0j),
            "weights has dtype complex128, expected float64",
        ),
        (
            dataclasses.replace(good, weights=good.weights.tolist()),
            "weights must be a NumPy array, got a list of 3 items",
        ),
        (dataclasses.replace(good, amplitude="x"), "amplitude must be a number, got 'x'"),
        (dataclasses.replace(good, amplitude=True), "amplitude must be a number, got True"),
        (dataclasses.replace(good, modes=("learn", "learn")), "modes has 2 entries, expected 3"),
        (dataclasses.replace(good, modes="lll"), "modes must be a list of strings, got 'lll'"),
        (
            dataclasses.replace(good, schema_version=True),
            "schema_version must be an integer, got True",
        ),
        (
            dataclasses.replace(good, params={"n_kernels": 25}),
            "params must be a DMPParams, got a mapping",
        ),
        (
            dataclasses.replace(good, phase_source={**good.phase_source, "period_index": 1.5}),
            "invalid phase source: period_index must be an integer, got 1.5",
        ),
        (
            dataclasses.replace(good, phase_source={**good.phase_source, "omega": 2j}),
            "invalid phase source: omega must be a number, got a value of type complex",
        ),
    ]
    for suffix in (".npz", ".json"):
        for state, expected in cases:
            path = target.with_suffix(suffix)
            if suffix == ".json":
                path.unlink(missing_ok=True)
            with pytest.raises(StateFileError) as info:
                write_state(state, path)
            assert str(info.value) == f"DMP state file {path}: {expected}"
            if suffix == ".npz":
                assert target.read_bytes() == before  # untouched
            else:
                assert not path.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.npz"]  # no temporary files left
    with pytest.raises(ConfigError) as cinfo:
        write_state(good.to_dict(), tmp_path / "d.json")  # type: ignore[arg-type]
    assert str(cinfo.value) == "state must be a DMPState, got dict"


def test_write_refuses_a_file_read_would_find_too_large(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(state_module, "MAX_STATE_BYTES", 1000)
    for suffix in (".npz", ".json"):
        path = tmp_path / f"s{suffix}"
        with pytest.raises(StateFileError) as info:
            write_state(_state(), path)
        assert re.fullmatch(
            rf"DMP state file {re.escape(str(path))}: too large \(\d+ bytes; the limit is 1000\)",
            str(info.value),
        )
        assert not path.exists()


def test_a_fit_that_overflowed_cannot_be_saved(tmp_path: Path) -> None:
    """NaN weights are refused when saving (here forced in, as fit_batch refuses to make them)."""
    dmp = PeriodicDMP(DMPParams(), [0.0], 1.0)
    dmp._w[0, 3] = math.nan
    path = tmp_path / "nan.json"
    with pytest.raises(StateFileError) as info:
        dmp.save(path)
    assert str(info.value) == f"DMP state file {path}: weights contains NaN or inf"
    assert not path.exists()


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_state_files_get_the_normal_permissions(tmp_path: Path, suffix: str) -> None:
    umask = os.umask(0o022)
    try:
        path = write_state(_state(), tmp_path / f"s{suffix}")
    finally:
        os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_state_files_go_through_the_package_atomic_writer(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    synced: list[Path] = []
    real = wiping.util.atomic._fsync_file
    monkeypatch.setattr(wiping.util.atomic, "_fsync_file", lambda p: (synced.append(p), real(p)))
    for suffix in (".npz", ".json"):
        path = write_state(_state(), tmp_path / f"s{suffix}")
        assert synced[-1].parent == tmp_path and synced[-1].name.startswith(".s.")
        assert synced[-1].suffix == suffix and path.exists()
    assert not hasattr(state_module, "_atomic_write")


# ------------------------------------------------------------------ property: mutations
def _small_states() -> list[DMPState]:
    """Two small valid states: an adaptive oscillator with M = 2, and a constant phase."""
    afo = PeriodicDMP(
        DMPParams(n_kernels=4),
        [0.1, -0.2],
        2.0,
        phase_source=AdaptiveFrequencyOscillator(2.0, AFOParams(n_harmonics=2)),
    )
    const = PeriodicDMP(DMPParams(n_kernels=3, r=2.0, p_max=3.0), [0.5], 1.0, phase=-1.0)
    for k in range(50):
        afo.learn_from_reference([0.1, 0.2], [0.0, 1.0], [1.0, 0.0])
        afo.step(0.01, signal=math.sin(0.02 * k))
        const.update_from_error([0.3])
        const.step(0.01)
    afo.set_mode(1, "repeat")
    const.set_mode(0, "adapt")
    return [afo.state(), const.state()]


STATES = _small_states()
_NOTABLE = [0, 1, -1, 3, 2**62 + 1, 10**400, 0.0, -0.0, 1e-300, 1e300, 0.05, 1.0, 2.5]
_NOTABLE += [2 * math.pi, "learn", "afo", "constant", "exact", [], {}]
JSON_SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=6)
    | st.sampled_from(_NOTABLE)
)
JSON_VALUES = st.recursive(
    JSON_SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=8,
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path into a parsed JSON document (not the root)."""
    out: list[tuple[Any, ...]] = []
    items = (
        node.items()
        if isinstance(node, dict)
        else enumerate(node)
        if isinstance(node, list)
        else []
    )
    for key, child in items:
        out.append((*prefix, key))
        out += _paths(child, (*prefix, key))
    return out


def _mutate_document(data: st.DataObject, doc: dict[str, Any]) -> None:
    """Replace, delete or add one value somewhere in ``doc``, in place."""
    path = data.draw(st.sampled_from(_paths(doc)))
    parent: Any = doc
    for key in path[:-1]:
        parent = parent[key]
    action = data.draw(st.sampled_from(["replace", "nudge", "nudge", "delete", "add"]))
    if action == "nudge":  # another number of the same magnitude: often still a valid state
        old = parent[path[-1]]
        scale = abs(old) if isinstance(old, float) and math.isfinite(old) else 1.0
        parent[path[-1]] = data.draw(st.integers(-3, 3) | st.floats(-2 * scale, 2 * scale))
    elif action == "replace":
        parent[path[-1]] = data.draw(JSON_VALUES)
    elif action == "delete":
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[data.draw(st.text(max_size=5))] = data.draw(JSON_VALUES)
    else:
        parent.insert(path[-1], data.draw(JSON_VALUES))


def _mutate_bytes(data: st.DataObject, raw: bytes) -> bytes:
    """Truncate, overwrite or insert random bytes."""
    action = data.draw(st.sampled_from(["truncate", "overwrite", "insert"]))
    at = data.draw(st.integers(0, len(raw)))
    if action == "truncate":
        return raw[:at]
    chunk = data.draw(st.binary(min_size=1, max_size=8))
    return raw[:at] + chunk + raw[at + len(chunk) * (action == "overwrite") :]


NPY_DTYPES = ["<f8", ">f8", "<f4", "<i8", "|b1", "<c16", "<U3", "|O"]


@st.composite
def _npy_entries(draw: st.DrawFn) -> bytes:
    """A .npy of a random dtype and shape (object arrays pickled, as np.save does)."""
    dtype = np.dtype(draw(st.sampled_from(NPY_DTYPES)))
    shape = draw(hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4))
    if dtype.kind == "O":
        arr = np.empty(shape, dtype=object)
        arr.fill(draw(JSON_SCALARS))
    else:
        arr = draw(hnp.arrays(dtype, shape))
    return _npy(arr)


@st.composite
def _npy_headers(draw: st.DrawFn) -> bytes:
    """A .npy header of any shape (negative, huge) and dtype, followed by random bytes."""
    descr = draw(st.sampled_from(["<f8", ">f8", "<f2", "|O", "|V8", "<U0", "<M8[s]", "<c8"]))
    shape = tuple(draw(st.lists(st.integers(-2, 2**70) | st.integers(0, 4), max_size=3)))
    buf = io.BytesIO()
    header = {"descr": descr, "fortran_order": draw(st.booleans()), "shape": shape}
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue() + draw(st.binary(max_size=48))


def _assert_reads_back_or_refuses(path: Path, tmp: Path) -> None:
    try:
        state = read_state(path)
    except StateFileError as exc:
        message = str(exc)
        assert message.startswith(f"DMP state file {path}: ") and "\n" not in message
        return
    again = read_state(write_state(state, tmp / f"again{path.suffix}"))
    _assert_same(again, state)
    PeriodicDMP.from_state(state)  # and it is usable


@settings(
    derandomize=True,
    max_examples=400,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_property_mutated_json_files_read_back_or_refuse(
    tmp_path: Path, data: st.DataObject
) -> None:
    doc = data.draw(st.sampled_from(STATES)).to_dict()
    if data.draw(st.booleans()):
        _mutate_document(data, doc)
        raw = json.dumps(doc).encode()
    else:
        raw = _mutate_bytes(data, json.dumps(doc, indent=1).encode())
    path = tmp_path / "s.json"
    path.write_bytes(raw)
    _assert_reads_back_or_refuses(path, tmp_path)


@settings(
    derandomize=True,
    max_examples=400,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_property_mutated_npz_files_read_back_or_refuse(
    tmp_path: Path, data: st.DataObject
) -> None:
    state = data.draw(st.sampled_from(STATES))
    members = _members(state)
    path = tmp_path / "s.npz"
    kind = data.draw(st.sampled_from(["meta", "entry", "delete", "bytes"]))
    if kind == "meta":
        meta = json.loads(str(_npz_entries(state)["meta"]))
        _mutate_document(data, meta)
        members["meta.npy"] = _npy(np.array(json.dumps(meta)))
    elif kind == "entry":
        name = data.draw(st.sampled_from([*members, "extra.npy", "goal"]))
        members[name] = data.draw(_npy_entries() | _npy_headers() | st.binary(max_size=64))
    elif kind == "delete":
        del members[data.draw(st.sampled_from(sorted(members)))]
    _zip(path, members, compress=data.draw(st.booleans()))
    if kind == "bytes":
        path.write_bytes(_mutate_bytes(data, path.read_bytes()))
    _assert_reads_back_or_refuses(path, tmp_path)
