"""The package's shape: small modules and functions, an import graph without cycles whose layers
point one way, private names kept private, and self-contained docs.

The layers, from the bottom (a module imports only from its own layer or below)::

    errors, util                         the exceptions; argument checks, atomic writes
    dmp, scene, person, perception       the primitive; the world (robots, table, tool, dirt);
                                         what the person brings; the camera
    adaptation, coaching, control        the force laws and coaching; impedance, IK, sensor
    cell                                 one scene, its controller and the physics loop
    config                               the scenario schema composing the parameter classes
    runner                               the closed loop of a run and what it records
    analysis                             metrics and figures of a finished run
    app, viz                             running scenarios, outputs, taps; Rerun, video
    envelope, envs, benchmarks           sweeps and claims; the Gym environment; benchmarks
    cli                                  the command line

An import inside ``if TYPE_CHECKING:`` is for annotations only and does not count; nor does one
inside a module's ``__getattr__``, which only forwards a name that moved (for one release).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "wiping"
MAX_FUNCTION_LINES = 60
MAX_MODULE_LINES = 500
TEXT_SUFFIXES = {".py", ".md", ".toml", ".xml", ".ipynb", ".txt", ".cfg", ".yml", ".yaml", ""}
SKIP_DIRS = {
    ".git",
    ".venv",
    "out",
    "site",
    ".mypy_cache",
    ".ruff_cache",
    ".pytest_cache",
    "__pycache__",
}
SKIP_SUFFIXES = (".egg-info",)
SKIP_PREFIXES = (".venv-",)
"""Second virtualenvs beside ``.venv`` (``.venv-old`` to compare dependency versions; ignored by
git as ``.venv-*/``)."""

LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "util"),
    ("dmp", "scene", "person", "perception"),
    ("adaptation", "coaching", "control"),
    ("cell",),
    ("config",),
    ("runner",),
    ("analysis",),
    ("app", "viz"),
    ("envelope", "envs", "benchmarks"),
    ("cli", "__main__"),
)
"""The layers of the module docstring, bottom first (names below ``wiping``)."""
ENTRY_POINTS = {"__init__.py", "__main__.py", "cli.py", "errors.py", "py.typed"}
"""What the top level of ``wiping/`` holds besides the packages."""
CONTROL_PATH = ("control", "cell", "scene", "dmp", "adaptation", "coaching", "runner")
"""The packages that compute the commands: none of them imports ``wiping.analysis``."""


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text())


def _runtime_imports(node: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    """The import statements under ``node``, leaving out ``if TYPE_CHECKING:`` blocks and
    ``__getattr__`` functions (module docstring)."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
            yield from (i for n in child.orelse for i in _runtime_imports_in(n))
            continue
        if isinstance(child, ast.FunctionDef) and child.name == "__getattr__":
            continue
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child
        yield from _runtime_imports(child)


def _runtime_imports_in(node: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        yield node
    yield from _runtime_imports(node)


@cache
def _graph() -> dict[str, set[str]]:
    """Module → the package's modules it imports at run time, with the packages whose
    ``__init__`` that runs (but the root's, and the module's own packages)."""
    names = {_name(p) for p in _modules()}
    graph: dict[str, set[str]] = {}
    for path in _modules():
        deps: set[str] = set()
        for node in _runtime_imports(_tree(path)):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif node.module and node.level == 0:
                targets = [
                    f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in names else node.module
                    for a in node.names
                ]
            else:
                continue
            for target in targets:
                parts = target.split(".")
                deps.update(
                    ".".join(parts[:k]) for k in range(2, len(parts) + 1) if parts[0] == "wiping"
                )
        me = _name(path)
        # a package's own modules are imported while its __init__ runs: no edge back to it
        graph[me] = {d for d in deps if d in names and d != me and not me.startswith(d + ".")}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` (its nodes in order), or ``None``."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return [*stack[stack.index(dep) :], dep]
            if dep not in state and (found := visit(dep)) is not None:
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)) is not None:
            return found
    return None


def _package(module: str) -> str:
    return module.split(".")[1] if "." in module else ""


def _layer(package: str) -> int:
    for i, layer in enumerate(LAYERS):
        if package in layer:
            return i
    raise AssertionError(f"wiping.{package} is in no layer of LAYERS")


def test_the_module_import_graph_has_no_cycle() -> None:
    assert _cycle(_graph()) is None


def test_the_package_import_graph_has_no_cycle() -> None:
    packages: dict[str, set[str]] = {}
    for module, deps in _graph().items():
        me = _package(module)
        packages.setdefault(me, set()).update(_package(d) for d in deps if _package(d) != me)
    assert _cycle(packages) is None


def test_layers_import_downward_only() -> None:
    """Every import goes to the module's own layer or below (module docstring)."""
    bad = []
    for module, deps in sorted(_graph().items()):
        if module == "wiping":
            continue
        mine = _layer(_package(module))
        bad += [f"{module} imports {d}" for d in sorted(deps) if _layer(_package(d)) > mine]
    assert not bad, bad


def test_the_control_path_imports_no_analysis() -> None:
    """Analysis reads finished runs; it never feeds the controller."""
    bad = [
        f"{module} imports {d}"
        for module, deps in sorted(_graph().items())
        if _package(module) in CONTROL_PATH
        for d in sorted(deps)
        if _package(d) == "analysis"
    ]
    assert not bad, bad


@pytest.mark.parametrize(
    ("layer", "forbidden"),
    [
        ("control", ("wiping.scene",)),
        ("dmp", ("wiping.scene",)),
        ("perception", ("wiping.dmp",)),
    ],
)
def test_siblings_do_not_know_each_other(layer: str, forbidden: tuple[str, ...]) -> None:
    """Within a layer too: the controller does not know the scene (the IK takes joint names and
    limits), the DMP knows nothing of the world, perception nothing of the DMP."""
    bad = [
        f"{module} imports {d}"
        for module, deps in sorted(_graph().items())
        if _package(module) == layer
        for d in sorted(deps)
        if d.startswith(forbidden)
    ]
    assert not bad, bad


def test_the_top_level_holds_only_the_entry_points() -> None:
    files = {p.name for p in PACKAGE.iterdir() if p.is_file() and p.suffix in (".py", ".typed")}
    assert files <= ENTRY_POINTS, sorted(files - ENTRY_POINTS)


def test_no_function_is_longer_than_60_lines() -> None:
    """Docstrings aside: a function that needs more holds two ideas."""
    long = []
    for path in _modules():
        for node in ast.walk(_tree(path)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                body = node.body
                if ast.get_docstring(node) is not None:
                    body = body[1:]
                if not body:
                    continue
                assert node.end_lineno is not None
                n = node.end_lineno - body[0].lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, long


def test_no_module_is_longer_than_500_lines() -> None:
    """The package's Python and C sources: a module is one idea."""
    sources = [*_modules(), *PACKAGE.rglob("*.c")]
    long = [
        f"{p.relative_to(ROOT)} ({n} lines)"
        for p in sorted(sources)
        if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES
    ]
    assert not long, long


def _private_names_defined(tree: ast.Module) -> set[str]:
    """The private names a module defines: ``self._x``/``cls._x`` attributes, functions,
    classes, methods and module-level names starting with one underscore."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            if node.value.id in ("self", "cls") and isinstance(node.ctx, ast.Store):
                out.add(node.attr)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            out.add(node.id)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.add(node.target.id)
    return {n for n in out if n.startswith("_") and not n.startswith("__")}


THIRD_PARTY_PRIVATE = {
    "_address": "MuJoCo's bindings: the address of an mjModel/mjData, the one handle on them that "
    "C code can take (wiping.cell.physics_loop)",
}
"""Private names of other packages that are read on purpose, with why."""


def test_no_module_reads_another_modules_private_names() -> None:
    """``obj._name`` only where the module itself defines ``_name`` (its own classes' state):
    no module reaches into another's internals, for speed or otherwise (but
    :data:`THIRD_PARTY_PRIVATE`)."""
    bad = []
    for path in _modules():
        tree = _tree(path)
        own = _private_names_defined(tree)
        for node in ast.walk(tree):
            if not isinstance(node, ast.Attribute) or not node.attr.startswith("_"):
                continue
            if node.attr.startswith("__") or node.attr in own or node.attr in THIRD_PARTY_PRIVATE:
                continue
            value = node.value
            if isinstance(value, ast.Name) and value.id in ("self", "cls"):
                continue
            bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {ast.unparse(node)}")
    assert not bad, bad


def _text_files() -> list[Path]:
    out = []
    for path in ROOT.rglob("*"):
        parts = path.relative_to(ROOT).parts
        if any(
            part in SKIP_DIRS or part.endswith(SKIP_SUFFIXES) or part.startswith(SKIP_PREFIXES)
            for part in parts
        ):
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
