"""The package's one compiled part: the physics-rate part of a task tick
(wiping/cell/_physics_loop.c; see wiping/cell/physics_loop.py).

Everything else is in pyproject.toml. The extension needs only a C compiler and Python's headers
(no MuJoCo or NumPy headers). Its calling convention, the header ``_physics_loop_layout.h``, is
generated here from the one declaration of the tick's memory, ``wiping/control/layout.py``
(loaded by its path: it imports nothing but the standard library). The extension is optional:
where it cannot be built, the package installs without it and runs the same ticks in Python.
"""

import importlib.util
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
LAYOUT = HERE / "wiping" / "control" / "layout.py"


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


setup(
    ext_modules=[
        Extension(
            "wiping.cell._physics_loop",
            sources=["wiping/cell/_physics_loop.c"],
            extra_compile_args=["-O2"] if not sys.platform.startswith("win") else [],
            optional=True,
        )
    ],
    cmdclass={"build_ext": BuildExt},
)
