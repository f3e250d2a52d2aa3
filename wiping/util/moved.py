"""The modules that moved in 0.2, under their old names, for one release.

0.2 grouped the package's flat modules by what they are (``CHANGELOG.md``). Code that imports a
module by its old name (``import wiping.scenario``, ``from wiping.metrics import per_period``)
still works until 0.3: :func:`install` puts a finder on :data:`sys.meta_path` that answers an
old name with the module it moved to (the same module object), or, for a module that was split,
with a module holding the public names of its parts; either way with a
:class:`DeprecationWarning` that names the new place.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
import warnings
from collections.abc import Sequence

MOVED: dict[str, tuple[str, ...]] = {
    "wiping._validation": ("wiping.util.validation",),
    "wiping.atomic": ("wiping.util.atomic",),
    "wiping.config_io": ("wiping.config.io",),
    "wiping.scenario": ("wiping.config.scenario", "wiping.config.load"),
    "wiping.experiment": ("wiping.app.experiment",),
    "wiping.outputs": ("wiping.app.outputs",),
    "wiping.taps": ("wiping.app.taps",),
    "wiping.progress": ("wiping.app.progress",),
    "wiping.tutor": ("wiping.person.tutor",),
    "wiping.demonstration": ("wiping.person.demonstration",),
    "wiping.tempo": ("wiping.person.tempo",),
    "wiping.patterns": ("wiping.person.patterns",),
    "wiping.sweep": ("wiping.envelope.sweep",),
    "wiping.metrics": ("wiping.analysis.metrics", "wiping.analysis.periods"),
    "wiping.metrics_normal": ("wiping.analysis.normal", "wiping.analysis.periods"),
    "wiping.coverage": ("wiping.scene.dirt", "wiping.runner.dirt", "wiping.analysis.coverage"),
    "wiping.figures": ("wiping.analysis.figures",),
    "wiping.figures_coverage": ("wiping.analysis.figures.coverage",),
    "wiping.figures_normal": ("wiping.analysis.figures.normal",),
    "wiping.control.physics_loop": ("wiping.cell.physics_loop",),
}
"""Old module name → the module(s) that now hold its names."""
REMOVED_IN = "0.3"


class MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds the old names of :data:`MOVED` (module docstring)."""

    def find_spec(
        self,
        fullname: str,
        path: Sequence[str] | None = None,
        target: types.ModuleType | None = None,
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType | None:
        """The default (empty) module: :meth:`exec_module` puts the real one in its place."""
        return None

    def exec_module(self, module: types.ModuleType) -> None:
        """Answer the old name with the module it moved to (the same object, its own
        ``__spec__`` untouched), or with a module of the public names of a split module's parts.

        The import system returns whatever ``sys.modules`` holds under the name after this runs.
        """
        name = module.__name__
        targets = MOVED[name]
        warnings.warn(
            f"{name} moved to {' and '.join(targets)}; the old name goes in {REMOVED_IN}",
            DeprecationWarning,
            stacklevel=2,
        )
        modules = [importlib.import_module(target) for target in targets]
        if len(modules) == 1:
            sys.modules[name] = modules[0]
            return
        module.__doc__ = f"Moved: the names of {', '.join(targets)}."
        for part in reversed(modules):  # the first target's names win
            module.__dict__.update((k, v) for k, v in vars(part).items() if not k.startswith("__"))


def install() -> None:
    """Put :class:`MovedFinder` on :data:`sys.meta_path` (once)."""
    if not any(isinstance(f, MovedFinder) for f in sys.meta_path):
        sys.meta_path.append(MovedFinder())
