"""Where the package's data is: the one way to find the bundled models, scenarios and envelopes.

The repository's top-level ``models/``, ``scenarios/`` and ``envelopes/`` are the source. A built
package (wheel, or a wheel built from the sdist) carries copies of them as ``wiping/_data/<kind>/``
(``setup.py``'s ``build_py`` step), found here through :mod:`importlib.resources`. A package run
from the checkout (an editable install, or the source tree on ``sys.path``) has no ``_data``, and
the folders are read where they are, next to the ``wiping/`` folder. Two environment variables
point the bundled names at another folder: ``$WIPING_SCENARIOS`` and ``$WIPING_ENVELOPES``.

Nothing here writes: the package's data is read-only (an installed one may sit in a read-only
``site-packages``).
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path
from typing import Literal, get_args

from wiping.errors import ConfigError

Kind = Literal["models", "scenarios", "envelopes"]
"""The kinds of bundled data, each a folder."""

KINDS: tuple[Kind, ...] = get_args(Kind)
ENV_OVERRIDES: dict[Kind, str] = {
    "scenarios": "WIPING_SCENARIOS",
    "envelopes": "WIPING_ENVELOPES",
}
"""The environment variable that replaces a kind's folder, where there is one."""
SUFFIXES: dict[Kind, str] = {"models": ".xml", "scenarios": ".toml", "envelopes": ".toml"}
"""The suffix of a kind's files (the bundled names are the files' stems)."""


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        valid = ", ".join(KINDS)
        raise ConfigError(f"kind must be one of {valid}, got {kind!r}")


def installed_dir(kind: Kind) -> Path | None:
    """The folder of ``kind`` inside the installed package (``wiping/_data/<kind>``), or ``None``
    where the package has none (it runs from the checkout)."""
    _check_kind(kind)
    resource = files("wiping") / "_data" / kind
    # a package on the file system (it carries a compiled extension, so it is never imported
    # from a zip file, where the folder would not be a path)
    return resource if isinstance(resource, Path) and resource.is_dir() else None


def checkout_dir(kind: Kind) -> Path | None:
    """The source folder of ``kind`` (the repository's top-level ``models/``, ...) where the
    package runs from the checkout, else ``None``."""
    _check_kind(kind)
    package = files("wiping")
    if not isinstance(package, Path):
        return None
    folder = package.parent / kind
    return folder if folder.is_dir() and (package.parent / "pyproject.toml").is_file() else None


def data_dir(kind: Kind) -> Path:
    """The folder of the bundled files of ``kind``: ``$WIPING_SCENARIOS`` /
    ``$WIPING_ENVELOPES`` where set, else the installed package's copy, else the checkout's.

    The folder may not exist (an override naming a missing folder, a package built without its
    data): :func:`bundled` then lists nothing.
    """
    _check_kind(kind)
    override = os.environ.get(ENV_OVERRIDES[kind], "") if kind in ENV_OVERRIDES else ""
    if override:
        return Path(override)
    for found in (installed_dir(kind), checkout_dir(kind)):
        if found is not None:
            return found
    return Path(str(files("wiping") / "_data" / kind))


def data_file(kind: Kind, name: str) -> Path:
    """The file ``name`` (with its suffix, e.g. ``"tool.xml"``) of the bundled ``kind``."""
    return data_dir(kind) / name


def bundled(kind: Kind) -> dict[str, Path]:
    """Name (the file's stem) → path of every bundled file of ``kind``, sorted by name."""
    folder = data_dir(kind)
    if not folder.is_dir():
        return {}
    pattern = f"*{SUFFIXES[kind]}"
    return {p.stem: p for p in sorted(folder.glob(pattern)) if p.is_file()}


__all__ = [
    "ENV_OVERRIDES",
    "KINDS",
    "SUFFIXES",
    "Kind",
    "bundled",
    "checkout_dir",
    "data_dir",
    "data_file",
    "installed_dir",
]
