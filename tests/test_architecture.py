"""The package's shape: small functions, the layers' import direction, self-contained docs."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "wiping"
MAX_FUNCTION_LINES = 100
TEXT_SUFFIXES = {".py", ".md", ".toml", ".xml", ".ipynb", ".txt", ".cfg", ".yml", ".yaml", ""}
SKIP_DIRS = {".git", ".venv", "out", ".mypy_cache", ".ruff_cache", ".pytest_cache", "__pycache__"}
SKIP_SUFFIXES = (".egg-info",)


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _imports(path: Path) -> set[str]:
    """Every module name ``path`` imports (absolute, as written)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_no_function_is_longer_than_100_lines() -> None:
    long = []
    for path in _modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                assert node.end_lineno is not None
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, long


@pytest.mark.parametrize(
    ("layer", "forbidden"),
    [
        ("control", ("wiping.scene", "wiping.runner", "wiping.scenario", "wiping.adaptation")),
        ("dmp", ("wiping.scene", "wiping.control", "wiping.runner", "wiping.adaptation")),
        ("adaptation", ("wiping.scene", "wiping.control", "wiping.runner", "wiping.cell")),
        ("coaching", ("wiping.scene", "wiping.control", "wiping.runner", "wiping.cell")),
        ("scene", ("wiping.control", "wiping.runner", "wiping.cell", "wiping.dmp")),
        ("runner", ("wiping.envs",)),
        (
            "perception",
            (
                "wiping.control",
                "wiping.runner",
                "wiping.cell",
                "wiping.dmp",
                "wiping.adaptation",
                "wiping.coaching",
                "wiping.scenario",
            ),
        ),
    ],
)
def test_layers_import_downward_only(layer: str, forbidden: tuple[str, ...]) -> None:
    """The control layer does not know the scene (the IK takes joint names and limits), the DMP
    and the laws know neither the simulator nor the runner, perception knows the scene (the
    camera and the markers) but neither the laws nor the runner."""
    bad = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        for name in _imports(path):
            if name.startswith(forbidden):
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not bad, bad


def _text_files() -> list[Path]:
    out = []
    for path in ROOT.rglob("*"):
        parts = path.relative_to(ROOT).parts
        if any(part in SKIP_DIRS or part.endswith(SKIP_SUFFIXES) for part in parts):
            continue
        if path.is_file() and path.suffix in TEXT_SUFFIXES and path.name != Path(__file__).name:
            out.append(path)
    return out


def test_nothing_refers_to_files_outside_the_repository() -> None:
    """The repository carries its own documentation: no pointer to notes that are not in it."""
    outside = ("PAPER.md", "SIM_NOTES", "shared/")
    bad = []
    for path in _text_files():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for word in outside:
            if word in text and not (ROOT / word.rstrip("/")).exists():
                bad.append(f"{path.relative_to(ROOT)} mentions {word}")
    assert not bad, bad
