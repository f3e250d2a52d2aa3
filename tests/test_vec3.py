"""wiping.util.vec3: the cross product equals numpy.cross to the bit."""

from __future__ import annotations

import numpy as np

from wiping.util.vec3 import cross


def test_cross_is_numpy_cross_to_the_bit() -> None:
    rng = np.random.default_rng(3)
    for scale in (1e-9, 1e-3, 1.0, 1e3):
        a = rng.normal(size=(2000, 3)) * scale
        b = rng.normal(size=(2000, 3))
        ours = np.array([cross(x, y) for x, y in zip(a, b, strict=True)])
        assert ours.tobytes() == np.cross(a, b).tobytes()


def test_cross_of_special_values_matches_numpy() -> None:
    cases = [
        ((0.0, -0.0, 1.0), (-0.0, 0.0, -1.0)),
        ((1e308, 1e308, 0.0), (1e308, -1e308, 1.0)),  # overflow to ±inf alike
        ((np.inf, 0.0, 1.0), (0.0, 1.0, 0.0)),
        ((np.nan, 1.0, 2.0), (3.0, 4.0, 5.0)),
    ]
    for a, b in cases:
        x, y = np.array(a), np.array(b)
        with np.errstate(over="ignore", invalid="ignore"):
            ours, ref = cross(x, y), np.cross(x, y)
        assert ours.dtype == ref.dtype and ours.shape == (3,)
        np.testing.assert_array_equal(ours, ref)
        assert np.array_equal(np.signbit(ours), np.signbit(ref))
