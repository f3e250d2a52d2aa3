"""Finding the tutor's markers in an RGB-D image, and tracking them over frames.

**Detection, per frame and marker** (:func:`detect`):

1. *Colour.* A pixel belongs to a marker of dominant channel k (red for ``marker1``, blue for
   ``marker2``) when c_k ≥ ``min_level`` and c_k ≥ ``dominance`` · c_j for both other channels j.
   Ratios, not thresholds on the colour itself, so that shading and the headlight's brightness do
   not matter; the orange arm (G ≈ 0.47 R), the skin-coloured hand (G ≈ 0.77 R), the grey table
   and the blue-grey floor (B ≈ 1.4 G) all fail the ratio of 3 that the markers (7.5 and 3)
   pass.
2. *Range.* Pixels farther than ``max_depth_m`` along the optical axis are dropped (the floor).
3. *Back-projection.* Pixel (u, v) (column, row from the top; centre at +½) with depth z along the
   optical axis, in the camera frame (x right, y up, looking along −z) and then in the world::

       p_c = ( (u + ½ − c_u) z / f,  −(v + ½ − c_v) z / f,  −z ),     p = t + R p_c

   with f, c_u, c_v the intrinsics and (R, t) the camera's pose, both taken from the model
   (:mod:`wiping.scene.camera`).
4. *Outliers.* When the points spread wider than a marker (some lie more than 1.5 radii from
   their mean), those farther than 2.5 radii from the points' median are dropped.
5. *Centre.* The visible points lie on the marker's surface (a sphere of known radius ρ, read
   from the model), so the centre c minimises Σi (‖pi − c‖ − ρ)² (Gauss–Newton, from the
   points' mean moved ρ/2 away from the camera). Unlike the points' centroid, which sits about
   ρ/2 in front of the centre and moves when part of the marker is hidden, the fit finds the
   centre from any visible cap.

A marker is detected when at least ``min_pixels`` pixels survive. A marker found in the previous
frame is first looked for in a window around its box (grown by its size on every side): a
search window, as trackers do, that costs a few hundred pixels instead of the whole image; where
it is not found there the whole image is searched.

**Tracking over frames** (:class:`MarkerTracker`): a frame exposed at t is available at
t + latency. Each marker's output is its newest available detection; when it is not detected
(hidden by the arm, or out of view) the last position is held for ``hold_s`` after the last
detection's exposure, then dropped (NaN) until it is seen again.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from wiping.util.validation import check_int, check_range

COLOUR_CHANNELS: tuple[int, int] = (0, 2)
"""Dominant colour channel of ``marker1`` (red) and ``marker2`` (blue)."""


@dataclass(frozen=True)
class TrackerParams:
    """Settings of the marker tracker; also the scenario's ``coaching.tracker`` section.

    Attributes:
        dominance: how many times a marker's colour channel must exceed each other channel, in
            [1.2, 10].
        min_level: the least value (0–255) of that channel, in [0, 255].
        min_pixels: fewest marker pixels for a detection, in [3, 10000].
        max_depth_m: pixels farther than this along the optical axis are ignored, m, in
            (0, 100].
        hold_s: how long a marker that is no longer seen keeps its last position, s, in
            [0, 10].
    """

    dominance: float = 2.6
    min_level: int = 50
    min_pixels: int = 5
    max_depth_m: float = 1.5
    hold_s: float = 0.5

    def __post_init__(self) -> None:
        check_range("dominance", self.dominance, 1.2, 10.0)
        check_int("min_level", self.min_level, 0, 255)
        check_int("min_pixels", self.min_pixels, 3, 10000)
        check_range("max_depth_m", self.max_depth_m, 0.0, 100.0, lo_open=True)
        check_range("hold_s", self.hold_s, 0.0, 10.0)


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of square pixels: focal length f and principal point (c_u, c_v), px."""

    width: int
    height: int
    f: float
    cu: float
    cv: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_deg: float) -> Intrinsics:
        """f = (H/2) / tan(fovy/2), principal point at the image centre."""
        f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
        return cls(width, height, f, 0.5 * width, 0.5 * height)

    def project(self, p_world: np.ndarray, t: np.ndarray, R: np.ndarray) -> np.ndarray:
        """(u, v) pixel coordinates (continuous; pixel centres at +½) of world points (…, 3)."""
        pc = (np.asarray(p_world) - t) @ R
        z = -pc[..., 2]
        u = self.cu + self.f * pc[..., 0] / z
        v = self.cv - self.f * pc[..., 1] / z
        return np.stack([u, v], axis=-1)


@dataclass
class Detection:
    """One marker in one frame.

    Attributes:
        position: world position of the centre, m, or NaN when not detected.
        pixel: (u, v) centroid of its pixels, or NaN.
        box: (u_min, v_min, u_max, v_max) of its pixels, or NaN.
        pixels: how many pixels it covered (after the range and outlier cuts).
    """

    position: np.ndarray
    pixel: np.ndarray
    box: np.ndarray
    pixels: int

    @property
    def found(self) -> bool:
        """Whether the marker was detected."""
        return bool(np.isfinite(self.position[0]))


def planes(rgb: np.ndarray) -> np.ndarray:
    """The image as three contiguous int16 colour planes, shape (3, H, W) (one pass; the masks
    of every marker are computed from it)."""
    return np.ascontiguousarray(np.moveaxis(rgb, -1, 0), dtype=np.int16)


def colour_mask(rgb: np.ndarray, channel: int, params: TrackerParams) -> np.ndarray:
    """Pixels whose ``channel`` dominates the other two (module docstring, step 1), (H, W) bool;
    ``rgb`` is an (H, W, 3) image or its :func:`planes`."""
    c = rgb if rgb.ndim == 3 and rgb.shape[0] == 3 and rgb.dtype == np.int16 else planes(rgb)
    c = np.ascontiguousarray(c) if not c.flags.c_contiguous else c
    main = c[channel]
    # c_k >= d c_j in integers: 16 c_k >= round(16 d) c_j (d to 1/16)
    scaled = main * np.int16(16)
    mask = main >= params.min_level
    k = np.int16(round(16 * params.dominance))
    for j in range(3):
        if j != channel:
            mask &= scaled >= c[j] * k
    ret: np.ndarray = mask
    return ret


def back_project(
    us: np.ndarray, vs: np.ndarray, z: np.ndarray, K: Intrinsics, t: np.ndarray, R: np.ndarray
) -> np.ndarray:
    """World points (n, 3) of pixels (column ``us``, row ``vs``) at depths ``z`` (step 3)."""
    pc = np.empty((z.size, 3))
    pc[:, 0] = (us + 0.5 - K.cu) * z / K.f
    pc[:, 1] = -(vs + 0.5 - K.cv) * z / K.f
    pc[:, 2] = -z
    return np.asarray(t + pc @ R.T)


def fit_sphere_centre(
    points: np.ndarray, radius: float, camera: np.ndarray, iterations: int = 3
) -> np.ndarray:
    """The centre c minimising Σ (‖pi − c‖ − ρ)² (step 5): Gauss–Newton, at most ``iterations``
    steps (from this start two or three reach 10 µm), stopping below 10 µm.

    Start: the points' mean moved 2ρ/3 away from ``camera`` (pixels sample a fully visible
    sphere's disc evenly, and the mean of √(1 − r²) over a unit disc is 2/3). With di = pi − c and
    ni = di / ‖di‖ the residuals ri = ‖di‖ − ρ have the Jacobian −niᵀ, so a step solves
    (Σ ni niᵀ) δ = Σ ri ni.
    """
    mean = points.mean(axis=0)
    away = mean - camera
    c = mean + (2.0 * radius / 3.0) * away / math.sqrt(float(away @ away))
    for _ in range(iterations):
        d = points - c
        dist = np.sqrt(np.einsum("ij,ij->i", d, d))
        np.maximum(dist, 1e-9, out=dist)
        n = d / dist[:, None]
        step = np.linalg.solve(n.T @ n + _RIDGE, n.T @ (dist - radius))
        c += step
        if float(np.abs(step).max()) < 1e-5:
            break
    ret: np.ndarray = c
    return ret


_RIDGE = 1e-9 * np.eye(3)
_MISSING = np.array([math.nan, math.nan, math.nan])


def _missing(pixels: int = 0) -> Detection:
    return Detection(_MISSING.copy(), _MISSING[:2].copy(), np.full(4, math.nan), pixels)


def search_window(box: np.ndarray, width: int, height: int) -> tuple[int, int, int, int] | None:
    """The window around a previous detection's ``box``: the box grown by its own width and
    height on every side, clipped to the image; ``None`` for no previous detection."""
    if not np.isfinite(box[0]):
        return None
    bw, bh = box[2] - box[0], box[3] - box[1]
    u0, v0 = max(int(box[0] - bw), 0), max(int(box[1] - bh), 0)
    u1, v1 = min(math.ceil(box[2] + bw), width), min(math.ceil(box[3] + bh), height)
    return u0, v0, u1, v1


def detect(
    rgb: np.ndarray,
    depth: np.ndarray,
    channel: int,
    K: Intrinsics,
    t: np.ndarray,
    R: np.ndarray,
    radius: float,
    params: TrackerParams,
    window: tuple[int, int, int, int] | None = None,
) -> Detection:
    """One marker of dominant colour ``channel`` in one RGB-D frame (module docstring); ``rgb``
    may be the frame's :func:`planes`. With ``window`` = (u0, v0, u1, v1) only those columns
    u0 ≤ u < u1 and rows v0 ≤ v < v1 are searched (a search window around where the marker was)."""
    c = rgb if rgb.ndim == 3 and rgb.shape[0] == 3 and rgb.dtype == np.int16 else planes(rgb)
    u0, v0 = 0, 0
    if window is not None:
        u0, v0, u1, v1 = window
        c, depth = c[:, v0:v1, u0:u1], depth[v0:v1, u0:u1]
    mask = colour_mask(c, channel, params)
    idx = np.flatnonzero(mask)
    if idx.size < params.min_pixels:
        return _missing(int(idx.size))
    z = depth.reshape(-1)[idx].astype(float)
    near = z <= params.max_depth_m
    idx, z = idx[near], z[near]
    if idx.size < params.min_pixels:
        return _missing(int(idx.size))
    vs, us = np.divmod(idx, depth.shape[1])
    us += u0
    vs += v0
    pts = back_project(us, vs, z, K, t, R)
    spread = pts - pts.mean(axis=0)
    if float(np.einsum("ij,ij->i", spread, spread).max()) > (1.5 * radius) ** 2:
        # something else of the marker's colour: keep what lies near the points' median
        off = pts - np.median(pts, axis=0)
        keep = np.einsum("ij,ij->i", off, off) <= (2.5 * radius) ** 2
        if int(keep.sum()) < params.min_pixels:
            return _missing(int(keep.sum()))
        pts, us, vs = pts[keep], us[keep], vs[keep]
    centre = fit_sphere_centre(pts, radius, t)
    pixel = np.array([us.mean() + 0.5, vs.mean() + 0.5])
    box = np.array([us.min(), vs.min(), us.max() + 1.0, vs.max() + 1.0], dtype=float)
    return Detection(centre, pixel, box, int(us.size))


class MarkerTracker:
    """Latency and dropouts over frames (module docstring, *Tracking over frames*).

    Args:
        n_markers: markers tracked.
        latency_s: time from a frame's exposure to its detections being available, s.
        hold_s: how long an unseen marker keeps its last position, s.

    Attributes:
        output: the tracked positions, (n_markers, 3), NaN rows for dropped markers.
    """

    def __init__(self, n_markers: int, latency_s: float, hold_s: float) -> None:
        self.latency_s, self.hold_s = latency_s, hold_s
        self.output = np.full((n_markers, 3), math.nan)
        self._last_seen = np.full(n_markers, -math.inf)
        self._pending: deque[tuple[float, np.ndarray]] = deque()

    def add_frame(self, t_exposure: float, positions: np.ndarray) -> None:
        """Queue the detections (n_markers, 3; NaN rows: not seen) of a frame exposed at
        ``t_exposure``."""
        self._pending.append((t_exposure, np.array(positions, dtype=float)))

    def update(self, t: float) -> np.ndarray:
        """Apply every queued frame available at ``t`` (exposed at or before t − latency, with
        1 µs of slack for the clock's rounding); returns :attr:`output`."""
        pending = self._pending
        while pending and pending[0][0] + self.latency_s <= t + 1e-6:
            t_exp, pos = pending.popleft()
            seen = np.isfinite(pos[:, 0])
            self.output[seen] = pos[seen]
            self._last_seen[seen] = t_exp
            stale = ~seen & (t_exp - self._last_seen > self.hold_s + 1e-9)
            self.output[stale] = math.nan
        return self.output
