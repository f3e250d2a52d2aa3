"""wiping: force-adaptive periodic movement primitives for a simulated KUKA arm wiping a table."""

from wiping.errors import (
    ActionError,
    ConfigError,
    DivergenceError,
    JointSpeedLimitError,
    ModelError,
    StateFileError,
    WipingError,
)
from wiping.util import moved as _moved

__version__ = "0.2.0"
"""The package's version: the one place to edit it (pyproject.toml reads it from here)."""

_moved.install()  # the old module names of 0.1, for one release (wiping.util.moved)


_LAZY = ("run", "run_method", "load_scenario", "write_outputs", "format_table")
"""Names from :mod:`wiping.app.experiment`, imported on first use (``import wiping`` stays
light)."""


def __getattr__(name: str) -> object:
    if name in _LAZY:
        from wiping.app import experiment

        return getattr(experiment, name)
    raise AttributeError(f"module 'wiping' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])


__all__ = [
    "ActionError",
    "ConfigError",
    "DivergenceError",
    "JointSpeedLimitError",
    "ModelError",
    "StateFileError",
    "WipingError",
    "__version__",
    "format_table",
    "load_scenario",
    "run",
    "run_method",
    "write_outputs",
]
