"""The results page and the README's headline table are what ``tools/results.py`` renders from
the committed metrics, byte for byte: a stale page fails (run ``make results-render``)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _results() -> ModuleType:
    spec = importlib.util.spec_from_file_location("wiping_tools_results", ROOT / "tools/results.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


results = _results()


def test_the_results_page_is_what_the_committed_metrics_render_to() -> None:
    assert results.PAGE.read_text(encoding="utf-8") == results.page()


def test_the_readme_table_is_what_the_committed_metrics_render_to() -> None:
    text = results.README.read_text(encoding="utf-8")
    assert results.BEGIN in text and results.END in text
    assert results.rendered_readme(text) == text
    block = text[text.index(results.BEGIN) : text.index(results.END)]
    assert all(f"`{h.scenario}`" in block for h in results.HEADLINES)


def test_check_reports_a_stale_page(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    stale = tmp_path / "results.md"
    stale.write_text(results.page().replace("| ok |", "| diverged |", 1), encoding="utf-8")
    monkeypatch.setattr(results, "PAGE", stale)
    monkeypatch.setattr(results, "ROOT", tmp_path)
    monkeypatch.setattr(results, "README", ROOT / "README.md")
    assert results.stale() == ["results.md"]
    assert results.main(["check"]) == 1


@pytest.mark.parametrize("robot", results.ROBOTS)
def test_every_bundled_scenario_has_committed_metrics(robot: str) -> None:
    """A new scenario needs ``make results`` (or ``tools/results.py run --only NAME``) too."""
    missing = [n for n in results.bundled() if results.load(n, robot) is None]
    assert not missing, f"no docs/results/metrics/<scenario>/{robot}/metrics.json for {missing}"


@pytest.mark.parametrize("pad", list(results.PADS))
def test_the_committed_metrics_are_results_only(pad: str) -> None:
    """Only ``metrics.json`` files, each of its scenario, robot and pad, without wall-clock
    entries."""
    root = results.PADS[pad][0]
    files = sorted(p for p in root.rglob("*") if p.is_file())
    assert files and all(p.name == "metrics.json" for p in files), files
    for path in files:
        data = json.loads(path.read_text())
        name, robot = path.parent.parent.name, path.parent.name
        assert data["scenario"] == name and data["config"]["robot"] == robot, path
        tool = data["config"]["tool"]
        # the sphere's files were recorded before the key existed, when the sphere was the default
        assert tool.get("pad", "sphere") == ("sphere" if pad == "sphere" else "flat"), path
        if pad != "sphere":
            assert tool["face_shape"] == ("rectangle" if pad == "rectangle" else "disc"), path
        assert results.strip_wall_clock(data) == data, path


@pytest.mark.parametrize("pad", list(results.PADS))
@pytest.mark.parametrize("robot", results.FLAT_ROBOTS)
def test_every_bundled_scenario_has_committed_metrics_of_each_pad(robot: str, pad: str) -> None:
    """Both pads in every scenario: each bundled one ran to its end with the sphere and with the
    flat pad's either face (``tools/results.py run --pad sphere|flat|rectangle --only NAME``)."""
    for name in results.bundled():
        m = results.load(name, robot, pad)
        assert m is not None, f"no {pad} metrics.json of {name} on {robot}"
        assert all(r["status"] == "ok" for r in m["runs"].values()), name


def test_the_readme_table_of_the_pads_is_rendered() -> None:
    text = results.README.read_text(encoding="utf-8")
    block = text[text.index(results.FLAT_BEGIN) : text.index(results.FLAT_END)]
    assert all(f"`{name}`" in block for name in results.FLAT_README)


def test_wall_clock_entries_are_stripped_at_any_depth() -> None:
    data = {"runs": {"diff": {"coverage_seconds": 1.5, "hysteresis": 0.1}}, "x": [{"a": 1}]}
    assert results.strip_wall_clock(data) == {
        "runs": {"diff": {"hysteresis": 0.1}},
        "x": [{"a": 1}],
    }


def test_a_run_over_its_rating_is_over() -> None:
    def metrics(*peaks: list[float]) -> dict[str, object]:
        return {"runs": {f"r{i}": {"joint_speed_peak_per_period": p} for i, p in enumerate(peaks)}}

    assert results.over_rating(metrics([0.9, 0.99], [1.001, 0.5]))
    assert not results.over_rating(metrics([0.9, 1.0], [0.5]))
    assert not results.over_rating(None)


@pytest.mark.parametrize("robot", results.FLAT_ROBOTS)
def test_a_pad_over_its_rating_shows_its_peak_not_its_figures(robot: str) -> None:
    """The three pads' table gives no figure of a run that took a joint past its rating."""
    names = list(results.bundled())
    rows = {row[0]: row for row in results.flat_rows(names, robot)}
    for name in names:
        row = rows.get(f"`{name}`")
        if row is None:
            continue
        for column, pad in ((2, "sphere"), (3, "flat"), (4, "rectangle")):
            m = results.load(name, robot, pad)
            if results.over_rating(m):
                assert row[column] == results.speed_cell(results.scenario_peak(m)), (name, pad)
