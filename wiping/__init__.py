"""wiping: force-adaptive periodic movement primitives for a simulated KUKA arm wiping a table."""

from typing import Any

from wiping.errors import ConfigError, DivergenceError, ModelError, StateFileError, WipingError

__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    # ``wiping.run`` and ``wiping.load_scenario`` without importing MuJoCo at ``import wiping``
    if name in ("run", "load_scenario"):
        from wiping import experiment

        return getattr(experiment, name)
    raise AttributeError(f"module 'wiping' has no attribute {name!r}")


__all__ = [
    "ConfigError",
    "DivergenceError",
    "ModelError",
    "StateFileError",
    "WipingError",
    "__version__",
    "load_scenario",
    "run",
]
