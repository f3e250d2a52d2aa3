"""wiping: force-adaptive periodic movement primitives for a simulated KUKA arm wiping a table."""

from wiping.errors import ConfigError, DivergenceError, ModelError, StateFileError, WipingError

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "DivergenceError",
    "ModelError",
    "StateFileError",
    "WipingError",
    "__version__",
]
