"""wiping.util.resources: the one way to the bundled models, scenarios and envelopes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import wiping
from wiping import ConfigError
from wiping.util import resources

ROOT = Path(__file__).resolve().parents[1]
INSTALLED = os.environ.get("WIPING_TEST_INSTALLED", "")
"""Set by tools/wheel_check.sh: the site-packages the package under test must come from."""


def _setup_data() -> dict[str, str]:
    """setup.py's ``DATA`` (the folders its ``build_py`` copies), read without running setup()."""
    text = (ROOT / "setup.py").read_text()
    start = text.index("DATA = ")
    namespace: dict[str, object] = {}
    exec(text[start : text.index("\n", start)], namespace)  # the one line, not setup()
    return namespace["DATA"]  # type: ignore[return-value]


def test_every_kind_is_a_folder_of_its_files() -> None:
    for kind in resources.KINDS:
        folder = resources.data_dir(kind)
        assert folder.is_dir(), kind
        names = resources.bundled(kind)
        assert names, kind
        assert all(p.suffix == resources.SUFFIXES[kind] for p in names.values())
    assert "flat_acquire" in resources.bundled("scenarios")
    assert "default" in resources.bundled("envelopes")
    assert {"tool", "world", "iiwa14", "lwr4"} <= set(resources.bundled("models"))
    assert resources.data_file("models", "tool.xml").is_file()


def test_setup_copies_exactly_the_kinds() -> None:
    data = _setup_data()
    assert tuple(data) == resources.KINDS
    assert {k: f"*{s}" for k, s in resources.SUFFIXES.items()} == data


@pytest.mark.skipif(bool(INSTALLED), reason="the checkout's layout: not in an installed package")
def test_from_the_checkout_the_top_level_folders_are_the_data() -> None:
    assert resources.installed_dir("scenarios") is None
    for kind in resources.KINDS:
        assert resources.checkout_dir(kind) == ROOT / kind
        assert resources.data_dir(kind) == ROOT / kind
        assert resources.bundled(kind) == {p.stem: p for p in sorted((ROOT / kind).glob("*.*"))}


@pytest.mark.skipif(not INSTALLED, reason="only against an installed wheel (tools/wheel_check.sh)")
def test_an_installed_package_reads_its_own_copy() -> None:
    site = Path(INSTALLED).resolve()
    assert Path(wiping.__file__).resolve().is_relative_to(site), wiping.__file__
    assert not Path(wiping.__file__).resolve().is_relative_to(ROOT)
    for kind in resources.KINDS:
        assert resources.checkout_dir(kind) is None
        folder = resources.data_dir(kind)
        assert folder == resources.installed_dir(kind)
        assert folder.resolve() == site / "wiping" / "_data" / kind
        assert sorted(resources.bundled(kind)) == sorted(p.stem for p in (ROOT / kind).glob("*.*"))
        for name, path in resources.bundled(kind).items():
            assert path.read_bytes() == (ROOT / kind / path.name).read_bytes(), name


def test_the_environment_replaces_scenarios_and_envelopes(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    (tmp_path / "mine.toml").write_text('name = "mine"\n')
    (tmp_path / "notes.txt").write_text("not a scenario")
    monkeypatch.setenv("WIPING_SCENARIOS", str(tmp_path))
    monkeypatch.setenv("WIPING_ENVELOPES", str(tmp_path / "missing"))
    assert resources.bundled("scenarios") == {"mine": tmp_path / "mine.toml"}
    assert resources.bundled("envelopes") == {}
    monkeypatch.setenv("WIPING_SCENARIOS", "")  # empty is unset
    assert "flat_acquire" in resources.bundled("scenarios")


def test_an_unknown_kind_is_one_line() -> None:
    with pytest.raises(ConfigError) as info:
        resources.data_dir("meshes")  # type: ignore[arg-type]
    assert str(info.value) == "kind must be one of models, scenarios, envelopes, got 'meshes'"


def _snapshot() -> dict[Path, int]:
    """Every file in the data folders, with its modification time."""
    folders = [resources.data_dir(kind) for kind in resources.KINDS]
    return {p: p.stat().st_mtime_ns for f in folders for p in f.rglob("*") if p.is_file()}


def test_nothing_is_written_into_the_data_while_a_scene_is_built() -> None:
    from wiping.scene.builder import SceneParams, build_model

    before = _snapshot()
    build_model(SceneParams(robot="lwr4"))
    assert _snapshot() == before


def test_the_scene_writer_needs_a_folder_outside_the_checkout(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from wiping.scene import builder

    monkeypatch.setattr(builder, "checkout_dir", lambda kind: None)
    with pytest.raises(SystemExit) as exc:
        builder.main([])
    assert exc.value.code == 2
    last = capsys.readouterr().err.splitlines()[-1]
    assert last.endswith(
        "error: --out-dir is required outside the checkout (an installed package is not written to)"
    )
    builder.main(["--out-dir", str(tmp_path)])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(builder.STATIC_SCENES)
