"""The package's exception hierarchy.

Every error the package raises on purpose derives from :class:`WipingError`, so
``except wiping.WipingError`` catches all of them. Messages are one line, name
the offending parameter and say what is valid; tests assert them exactly.
"""

from __future__ import annotations


class WipingError(Exception):
    """Base class of every error raised by :mod:`wiping`."""


class ConfigError(WipingError, ValueError):
    """A parameter or configuration value is invalid (wrong type, out of range, unknown key)."""


class ModelError(WipingError):
    """A MuJoCo model could not be built or lacks an element the package needs."""


class StateFileError(WipingError):
    """A saved state file cannot be read: wrong schema version, shape mismatch, corrupt file."""


class DivergenceError(WipingError):
    """A simulation became unstable (NaN, excessive force, MuJoCo instability warning)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class JointSpeedLimitError(DivergenceError):
    """An arm joint stayed above its rated speed for longer than the grace: the cell stops as the
    robot's safety would (``control.joint_speed_stop``; a run ends ``joint_speed_limit``)."""


class ActionError(WipingError, ValueError):
    """An action handed to the Gym environment is invalid (wrong shape, not finite, out of
    bounds); :mod:`wiping.envs`."""
