"""DMP state files: exact round trips, schema version and shape errors (StateFileError)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from wiping import StateFileError
from wiping.dmp import (
    SCHEMA_VERSION,
    AdaptiveFrequencyOscillator,
    DMPParams,
    DMPState,
    PeriodicDMP,
    read_state,
    write_state,
)


def _state(n_dofs: int = 3, n_kernels: int = 25) -> DMPState:
    params = DMPParams(n_kernels=n_kernels, integrator="exact")
    dmp = PeriodicDMP(
        params,
        goal=np.arange(n_dofs) * 0.1,
        omega=3.0,
        phase_source=AdaptiveFrequencyOscillator(3.0),
    )
    rng = np.random.default_rng(0)
    for k in range(300):
        dmp.learn_from_reference(rng.normal(size=n_dofs), rng.normal(size=n_dofs), np.zeros(n_dofs))
        dmp.step(0.002, signal=np.sin(3.1 * k * 0.002))
    dmp.set_mode(0, "adapt")
    return dmp.state()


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


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_other_schema_version(tmp_path: Path, suffix: str) -> None:
    path = write_state(dataclasses.replace(_state(), schema_version=3), tmp_path / f"s{suffix}")
    with pytest.raises(StateFileError) as info:
        read_state(path)
    assert str(info.value) == (
        f"DMP state file {path}: schema_version 3 is not supported "
        f"(this version of wiping reads schema_version 1, {SCHEMA_VERSION})"
    )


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
    bad = dataclasses.replace(good, weights=good.weights[:, :24])
    path = write_state(bad, tmp_path / f"s{suffix}")
    with pytest.raises(StateFileError) as info:
        read_state(path)
    assert str(info.value) == (
        f"DMP state file {path}: weights has shape (3, 24), expected (3, 25) "
        "for n_dofs=3, n_kernels=25"
    )
    path = write_state(dataclasses.replace(good, modes=("learn", "learn")), tmp_path / f"m{suffix}")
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
    assert str(info.value).startswith(
        f"DMP state file {path}: invalid phase source: phase source kind must be"
    )


def test_write_is_atomic(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "s.npz"
    write_state(_state(), path)
    write_state(_state(2, 5), path)  # replaced in one move
    assert read_state(path).n_dofs == 2
    assert sorted(p.name for p in path.parent.iterdir()) == ["s.npz"]
