"""MkDocs hook: the *Scenario keys* page, generated at build time so that it cannot drift.

The page (``scenario-keys.md``, never committed) is made from the schema itself,
:class:`wiping.config.scenario.Scenario` and the parameter classes it composes: every key as its
dotted path, its type and default from the dataclass fields, and its description and valid range
from the ``Attributes:`` section of the class's docstring (the ranges the classes validate are
written there); then the bundled scenarios of ``scenarios/*.toml`` with their descriptions and the
keys each sets. ``mkdocs.yml`` names this file under ``hooks``; ``python tools/docs_hooks.py``
prints the page.

The docstrings' RST roles (``:class:`~wiping.cell.loop.PythonLoop```), which mkdocstrings leaves
as text, become cross-references here too: links where the object is in the API reference, plain
code elsewhere (:func:`on_page_content`).
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import re
import sys
import tomllib
import types
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

ROOT = Path(__file__).resolve().parents[1]
PAGE = "scenario-keys.md"
ROLE = re.compile(r":(?:class|mod|func|data|attr|meth|obj):`(~?)([^`]+)`")
RANGE = re.compile(r"\bin ([\[(][^\])\[(]*[\])])")
ROLE_HTML = re.compile(r":(?:class|mod|func|data|attr|meth|obj|exc):<code>(~?)([\w.]+)</code>")
"""An RST role as mkdocstrings leaves it in the HTML of a docstring."""
ATTR = re.compile(r"^ {4}([A-Za-z_][\w, ]*):\s*(.*)$")


def _roles(text: str) -> str:
    """RST roles (``:class:`~a.b.C```) as Markdown code (``C``)."""

    def code(m: re.Match[str]) -> str:
        return f"`{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}`"

    return ROLE.sub(code, text).replace("``", "`")


def attributes(cls: type) -> dict[str, str]:
    """The ``Attributes:`` entries of a class's docstring, ``{field: description}``."""
    doc = inspect.getdoc(cls) or ""
    out: dict[str, str] = {}
    names: list[str] = []
    inside = False
    for line in doc.splitlines():
        if line.strip() == "Attributes:":
            inside = True
            continue
        if not inside:
            continue
        m = ATTR.match(line)
        if m:
            names = [n.strip() for n in m.group(1).split(",")]
            for n in names:
                out[n] = m.group(2).strip()
        elif line.startswith("        ") and names:
            for n in names:
                out[n] += " " + line.strip()
        elif line.strip():
            break
    return {k: _roles(v) for k, v in out.items()}


def summary(cls: type) -> str:
    """A class's docstring without its ``Attributes:`` section, as Markdown."""
    doc = inspect.getdoc(cls) or ""
    return _roles(doc.split("Attributes:")[0].strip())


def dataclass_of(tp: Any) -> type | None:
    """The dataclass in ``tp`` (``X``, ``X | None``, ``list[X]``), if any."""
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return tp
    for arg in get_args(tp):
        found = dataclass_of(arg)
        if found is not None:
            return found
    return None


def type_name(tp: Any) -> str:
    """A field's type in words (``float``, ``"a" or "b"``, ``float or unset``)."""
    origin = get_origin(tp)
    if origin is Literal:
        return " or ".join(f'"{a}"' for a in get_args(tp))
    if origin in (Union, types.UnionType):
        parts = [type_name(a) for a in get_args(tp) if a is not type(None)]
        unset = " or unset" if type(None) in get_args(tp) else ""
        return " or ".join(dict.fromkeys(parts)) + unset
    if origin in (tuple, list):
        args = get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            return f"{len(args)} × {type_name(args[0])}" if len(set(args)) == 1 else "array"
        return f"list of {type_name(args[0])}" if args else "list"
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return "table"
    return getattr(tp, "__name__", str(tp))


def default_text(f: dataclasses.Field[Any]) -> str:
    """A field's default as it would be written in TOML (``–`` if it has none)."""
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return "–"
    if value is None:
        return "unset"
    if dataclasses.is_dataclass(value):
        return "(section)"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, (tuple, list)):
        return "`[" + ", ".join(json.dumps(v) for v in value) + "]`"
    return f"`{value!r}`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def top_level() -> dict[str, str]:
    """What the schema's top-level keys mean (``Scenario`` has no ``Attributes:`` section), with
    the choices taken from the code."""
    from wiping.config.scenario import METHODS, NAME_RE
    from wiping.scene.robots import robot_names

    robots = ", ".join(f'`"{r}"`' for r in robot_names())
    return {
        "name": "one path component, as it names the output folder `out/<name>` "
        f"(`{NAME_RE.pattern}`)",
        "description": "one line, shown by `wiping list`",
        "robot": f"one of {robots}",
        "seed": "the random seed (sensor noise, the demonstration's variability)",
        "methods": "the force laws to run, one run each, no repeats: "
        + ", ".join(f'`"{m}"`' for m in METHODS),
    }


def section(path: str, cls: type, array: bool = False) -> list[str]:
    """The Markdown of one section: a heading, the class's text and a table of its keys."""
    hints = get_type_hints(cls)
    described = attributes(cls) or (top_level() if not path else {})
    title = (f"`[[{path}]]`" if array else f"`[{path}]`") if path else "Top level"
    lines = [f"## {title}", "", f"`{cls.__module__}.{cls.__qualname__}`: {summary(cls)}", ""]
    lines += ["| key | type | default | range | description |", "|---|---|---|---|---|"]
    nested: list[tuple[str, type, bool]] = []
    for f in dataclasses.fields(cls):
        key = f"{path}.{f.name}" if path else f.name
        sub = dataclass_of(hints[f.name])
        if sub is not None:
            nested.append((key, sub, get_origin(hints[f.name]) is list))
        text = described.get(f.name, "")
        if sub is not None and not text:
            text = f"see [`[{key}]`](#{_anchor(key)})"
        m = RANGE.search(text)
        rng = f"`{m.group(1)}`" if m else ""
        row = [f"`{key}`", type_name(hints[f.name]), default_text(f), rng, text]
        lines.append("| " + " | ".join(_cell(c) for c in row) + " |")
    lines.append("")
    for key, sub, is_array in nested:
        lines += section(key, sub, is_array)
    return lines


def _anchor(key: str) -> str:
    """The anchor MkDocs's toc gives the heading of section ``key``."""
    return re.sub(r"[^\w-]", "", key.replace(".", "")).lower()


def _flatten(data: dict[str, Any], prefix: str = "") -> list[str]:
    out = []
    for k, v in data.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out += _flatten(v, key + ".")
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            out.append(f"`{key}` ({len(v)} entries)")
        else:
            out.append(f"`{key}`")
    return out


def bundled_table() -> list[str]:
    """The bundled scenarios: name, description, methods and the keys each file sets."""
    lines = ["| scenario | description | methods | keys it sets |", "|---|---|---|---|"]
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        name, desc = data.pop("name", path.stem), data.pop("description", "")
        methods = ", ".join(data.pop("methods", ["velocity_resolved"]))
        row = [f"`{name}`", desc, methods, ", ".join(_flatten(data))]
        lines.append("| " + " | ".join(_cell(c) for c in row) + " |")
    return lines


def page() -> str:
    """The whole page, Markdown."""
    from wiping.config.scenario import Scenario

    head = [
        "# Scenario keys",
        "",
        "*Generated at build time from `wiping/config/scenario.py` and `scenarios/*.toml` "
        "(`tools/docs_hooks.py`): the schema is the source, this page cannot drift from it.*",
        "",
        "A scenario is a TOML file; every key below can be written in it or given on the command "
        "line as `--set KEY=VALUE` (`wiping run NAME --set task.periods=5`). Units are SI and "
        "appear in the names (`_m`, `_s`, `_n`, `_hz`, `_deg`). A value out of its range, of the "
        "wrong type or an unknown key stops before anything runs, naming the key. Constraints "
        "between keys are checked by `Scenario` (see its text below).",
        "",
        "## Bundled scenarios",
        "",
        *bundled_table(),
        "",
    ]
    return "\n".join(head + section("", Scenario))


def on_files(files: Any, config: Any) -> Any:
    """MkDocs event: add the generated page to the site's files."""
    from mkdocs.structure.files import File

    files.append(File.generated(config, PAGE, content=page()))
    return files


def on_page_content(html: str, **kwargs: Any) -> str:
    """MkDocs event: the docstrings' RST roles (``:class:`~wiping.cell.loop.PythonLoop```) as
    cross-references (``PythonLoop``, linked where the object is on the site, else plain code)."""

    def ref(m: re.Match[str]) -> str:
        target = m.group(2)
        shown = target.rsplit(".", 1)[-1] if m.group(1) else target
        return f'<autoref identifier="{target}" optional><code>{shown}</code></autoref>'

    return ROLE_HTML.sub(ref, html)


if __name__ == "__main__":
    sys.stdout.write(page())
