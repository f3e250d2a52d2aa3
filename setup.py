"""The package's one compiled part, the physics-rate part of a task tick
(wiping/cell/_physics_loop.c; see wiping/cell/physics_loop.py), and its data.

Everything else is in pyproject.toml. The extension needs only a C compiler and Python's headers
(no MuJoCo or NumPy headers). Its calling convention, the header ``_physics_loop_layout.h``, is
generated here from the one declaration of the tick's memory, ``wiping/control/layout.py``
(loaded by its path: it imports nothing but the standard library). The extension is optional:
where it cannot be built, the package installs without it and runs the same ticks in Python.

The data: the repository's top-level ``models/``, ``scenarios/`` and ``envelopes/`` (the source;
MANIFEST.in puts them in the sdist) are copied by ``build_py`` into the built package as
``wiping/_data/<kind>/``, where ``wiping.util.resources`` finds them through
``importlib.resources``. An editable install copies nothing: the package then reads the folders
where they are.
"""

import importlib.util
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
LAYOUT = HERE / "wiping" / "control" / "layout.py"
DATA = {"models": "*.xml", "scenarios": "*.toml", "envelopes": "*.toml"}
"""The data folders (``wiping.util.resources.KINDS``) and the files of each that are bundled."""


def layout_header() -> str:
    """The C header of the tick's calling convention (``wiping.control.layout.c_header``)."""
    spec = importlib.util.spec_from_file_location("_wiping_tick_layout", LAYOUT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module.c_header()


class BuildExt(build_ext):
    """``build_ext`` that writes the generated header first, into the build's temporary folder."""

    def run(self) -> None:
        include = Path(self.build_temp) / "include"
        include.mkdir(parents=True, exist_ok=True)
        (include / "_physics_loop_layout.h").write_text(layout_header())
        for ext in self.extensions:
            ext.include_dirs.append(str(include))
        super().run()


class BuildPy(build_py):
    """``build_py`` that also copies the data folders into ``wiping/_data/`` of the build."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for kind, pattern in DATA.items():
            files = sorted((HERE / kind).glob(pattern))
            if not files:
                raise SystemExit(f"setup.py: no {pattern} in {HERE / kind} (the package's data)")
            target = Path(self.build_lib) / "wiping" / "_data" / kind
            self.mkpath(str(target))
            for source in files:
                self.copy_file(str(source), str(target / source.name))


setup(
    ext_modules=[
        Extension(
            "wiping.cell._physics_loop",
            sources=[f"wiping/cell/{n}.c" for n in ("_physics_loop", "_linalg", "_contact_patch")],
            extra_compile_args=["-O2"] if not sys.platform.startswith("win") else [],
            optional=True,
        )
    ],
    cmdclass={"build_ext": BuildExt, "build_py": BuildPy},
)
