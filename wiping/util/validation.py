"""Small checks shared by the parameter dataclasses.

Each raises :class:`~wiping.errors.ConfigError` with a one-line message of the form
``"<name> must be <condition>, got <value>"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from wiping.errors import ConfigError


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value)


def check_finite(name: str, value: float) -> float:
    """Return ``float(value)`` if it is a finite number, else raise."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {_fmt(value)}") from None
    if not math.isfinite(v):
        raise ConfigError(f"{name} must be finite, got {_fmt(v)}")
    return v


def check_positive(name: str, value: float) -> float:
    """``value > 0``."""
    v = check_finite(name, value)
    if v <= 0.0:
        raise ConfigError(f"{name} must be > 0, got {_fmt(v)}")
    return v


def check_nonnegative(name: str, value: float) -> float:
    """``value >= 0``."""
    v = check_finite(name, value)
    if v < 0.0:
        raise ConfigError(f"{name} must be >= 0, got {_fmt(v)}")
    return v


def check_range(
    name: str,
    value: float,
    lo: float,
    hi: float,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """``lo <= value <= hi`` (either end optionally open)."""
    v = check_finite(name, value)
    bad_lo = v <= lo if lo_open else v < lo
    bad_hi = v >= hi if hi_open else v > hi
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ConfigError(f"{name} must be in {left}{_fmt(lo)}, {_fmt(hi)}{right}, got {_fmt(v)}")
    return v


def check_int(name: str, value: int, lo: int, hi: int | None = None) -> int:
    """An integer with ``lo <= value`` (and ``<= hi`` when given)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name} must be an integer, got {_fmt(value)}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ConfigError(f"{name} must be {rng}, got {v}")
    return v


def check_task_rate(task_hz: float, physics_hz: float) -> int:
    """``task_hz`` divides ``physics_hz`` into a whole number of physics steps; returns it."""
    ratio = physics_hz / task_hz
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ConfigError(
            f"task_hz must divide physics_hz ({physics_hz:g}) into a whole number of "
            f"physics steps, got {task_hz:g} (ratio {ratio:g})"
        )
    return round(ratio)


def check_choice(name: str, value: str, choices: Sequence[str]) -> str:
    """One of ``choices``."""
    if value not in choices:
        opts = ", ".join(repr(c) for c in choices)
        raise ConfigError(f"{name} must be one of {opts}, got {_fmt(value)}")
    return value


def check_vector(name: str, value: ArrayLike, size: int) -> np.ndarray:
    """A finite float vector of length ``size``."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be {size} numbers, got {_fmt(value)}") from None
    if arr.size != size:
        raise ConfigError(f"{name} must have {size} elements, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} must be finite, got {arr.tolist()}")
    return arr
