"""Velocities and accelerations of a periodic signal sampled over whole periods.

A demonstration for the batch fit covers an integer number of periods, sampled uniformly
without repeating the first sample at the end. Treating the record as one period of a
periodic signal, the derivatives need no one-sided formulas at the ends (no wrap-around
artefacts):

- ``"fft"``: spectral differentiation, ẏ = F⁻¹(iω F y), ÿ = F⁻¹(−ω² F y); exact for a
  band-limited signal. For an even number of samples the Nyquist bin is dropped from ẏ
  (its derivative is not real), kept in ÿ.
- ``"central"``: fourth-order periodic central differences (indices taken modulo K)::

      ẏ_k = (−y_{k+2} + 8 y_{k+1} − 8 y_{k−1} + y_{k−2}) / (12 dt)
      ÿ_k = (−y_{k+2} + 16 y_{k+1} − 30 y_k + 16 y_{k−1} − y_{k−2}) / (12 dt²)
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from wiping.errors import ConfigError
from wiping.util.validation import check_choice, check_positive

FloatArray = NDArray[np.float64]
METHODS: tuple[str, ...] = ("fft", "central")


def periodic_derivatives(
    y: FloatArray, dt: float, method: str = "fft"
) -> tuple[FloatArray, FloatArray]:
    """(ẏ, ÿ) of samples ``y`` (shape (K,) or (K, n)) of a periodic signal, period K·dt."""
    check_choice("method", method, METHODS)
    step = check_positive("dt", dt)
    arr = np.asarray(y, dtype=float)
    if arr.ndim not in (1, 2):
        raise ConfigError(f"y must be 1-D or 2-D, got {arr.ndim} dimensions")
    k = arr.shape[0]
    if k < 5:
        raise ConfigError(f"y must have at least 5 samples, got {k}")
    if method == "fft":
        spec = np.fft.rfft(arr, axis=0)
        w = 2.0 * math.pi * np.fft.rfftfreq(k, d=step)
        shape = (-1,) + (1,) * (arr.ndim - 1)
        iw = (1j * w).reshape(shape)
        d1 = iw * spec
        if k % 2 == 0:
            d1[-1] = 0.0
        d2 = -(w**2).reshape(shape) * spec
        return np.fft.irfft(d1, n=k, axis=0), np.fft.irfft(d2, n=k, axis=0)
    p1 = np.roll(arr, -1, axis=0)
    p2 = np.roll(arr, -2, axis=0)
    m1 = np.roll(arr, 1, axis=0)
    m2 = np.roll(arr, 2, axis=0)
    yd = (-p2 + 8.0 * p1 - 8.0 * m1 + m2) / (12.0 * step)
    ydd = (-p2 + 16.0 * p1 - 30.0 * arr + 16.0 * m1 - m2) / (12.0 * step * step)
    return yd, ydd
