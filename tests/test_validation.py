"""Shared parameter checks: one-line messages naming the parameter and the valid range."""

import math

import numpy as np
import pytest

from wiping import ConfigError, WipingError
from wiping.util.validation import (
    check_choice,
    check_int,
    check_positive,
    check_range,
    check_vector,
)


def test_config_error_is_a_wiping_error_and_a_value_error() -> None:
    assert issubclass(ConfigError, WipingError)
    assert issubclass(ConfigError, ValueError)


def test_positive() -> None:
    assert check_positive("k", 2) == 2.0
    with pytest.raises(ConfigError, match=r"^k must be > 0, got -1$"):
        check_positive("k", -1.0)
    with pytest.raises(ConfigError, match=r"^k must be finite, got nan$"):
        check_positive("k", math.nan)
    with pytest.raises(ConfigError, match=r"^k must be a number, got 'a'$"):
        check_positive("k", "a")  # type: ignore[arg-type]


def test_range_open_and_closed() -> None:
    assert check_range("lam", 1.0, 0.0, 1.0, lo_open=True) == 1.0
    with pytest.raises(ConfigError, match=r"^lam must be in \(0, 1\], got 0$"):
        check_range("lam", 0.0, 0.0, 1.0, lo_open=True)
    with pytest.raises(ConfigError, match=r"^tilt must be in \[0, 45\), got 45$"):
        check_range("tilt", 45.0, 0.0, 45.0, hi_open=True)


def test_int_choice_vector() -> None:
    assert check_int("n", 3, 2) == 3
    with pytest.raises(ConfigError, match=r"^n must be >= 2, got 1$"):
        check_int("n", 1, 2)
    with pytest.raises(ConfigError, match=r"^n must be an integer, got 2.5$"):
        check_int("n", 2.5, 2)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^robot must be one of 'iiwa14', 'lwr4', got 'ur5'$"):
        check_choice("robot", "ur5", ("iiwa14", "lwr4"))
    np.testing.assert_array_equal(check_vector("v", [1, 2, 3], 3), [1.0, 2.0, 3.0])
    with pytest.raises(ConfigError, match=r"^v must have 3 elements, got 2$"):
        check_vector("v", [1, 2], 3)


def test_task_rate_divides_physics_rate() -> None:
    from wiping.util.validation import check_task_rate

    assert check_task_rate(250.0, 1000.0) == 4
    msg = r"^task_hz must divide physics_hz \(1000\) into a whole number of physics steps, got 300"
    with pytest.raises(ConfigError, match=msg):
        check_task_rate(300.0, 1000.0)
