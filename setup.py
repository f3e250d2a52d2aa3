"""The package's one compiled part: the physics steps of a task tick
(wiping/cell/_physics_loop.c; see wiping/cell/physics_loop.py).

Everything else is in pyproject.toml. The extension needs only a C compiler and Python's headers
(no MuJoCo or NumPy headers). It is optional: where it cannot be built, the package installs
without it and runs the same ticks in Python.
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "wiping.cell._physics_loop",
            sources=["wiping/cell/_physics_loop.c"],
            extra_compile_args=["-O2"] if not __import__("sys").platform.startswith("win") else [],
            optional=True,
        )
    ]
)
