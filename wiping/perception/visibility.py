"""Ground truth for the tracker: where the markers really are, and whether the camera can see them.

Not part of perception (the tracker never uses it): it is how the detections are scored. A
marker is *visible* in a frame when its centre projects into the image and at least half of
:data:`SAMPLES` rays from the camera centre to points on the marker's camera-facing surface reach
the marker before any other drawn geom (``mj_ray`` over geom groups 0–2, the groups the camera
renders). The points are the surface points in front of the centre at offsets
ρ (a u + b w) from the line of sight, u, w ⟂ to it, for (a, b) = (0, 0) and 8 directions at
0.6 ρ: a marker half hidden behind the arm, or sunk half into the table, counts as visible when
most of what the camera would see of it is there.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from wiping.perception.tracker import Intrinsics

SAMPLES = 9
"""Rays per marker and frame."""
VISIBLE_SHARE = 0.5
"""Share of the rays that must reach the marker for it to count as visible."""
_OFFSETS = [(0.0, 0.0)] + [
    (0.6 * math.cos(a), 0.6 * math.sin(a)) for a in np.linspace(0.0, 2 * math.pi, 8, endpoint=False)
]
_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)


class Visibility:
    """Scores the visibility of the marker geoms ``geoms`` from the camera (module docstring).

    Args:
        model: the cell's model.
        geoms: the marker geoms' ids (spheres).
        K: the camera's intrinsics.
    """

    def __init__(self, model: mujoco.MjModel, geoms: list[int], K: Intrinsics) -> None:
        self.model, self.geoms, self.K = model, list(geoms), K
        self._hit = np.zeros(1, dtype=np.int32)

    def share(
        self, data: mujoco.MjData, geom: int, cam_pos: np.ndarray, cam_R: np.ndarray
    ) -> float:
        """Share of the sample rays that reach ``geom`` first (0 when its centre is outside the
        image or behind the camera)."""
        m = self.model
        c = np.array(data.geom_xpos[geom])
        K = self.K
        pc = (c - cam_pos) @ cam_R
        if pc[2] >= 0.0:
            return 0.0
        u, v = K.project(c, cam_pos, cam_R)
        if not (0.0 <= u < K.width and 0.0 <= v < K.height):
            return 0.0
        rho = float(m.geom_size[geom][0])
        sight = c - cam_pos
        sight /= np.linalg.norm(sight)
        a = np.array([sight[1], -sight[0], 0.0])  # sight × z: horizontal, across the sight line
        a /= math.hypot(a[0], a[1])
        b = np.array(  # a × sight
            [
                a[1] * sight[2] - a[2] * sight[1],
                a[2] * sight[0] - a[0] * sight[2],
                a[0] * sight[1] - a[1] * sight[0],
            ]
        )
        hits = 0
        for x, y in _OFFSETS:
            p = c + rho * (x * a + y * b - math.sqrt(max(1.0 - x * x - y * y, 0.0)) * sight)
            mujoco.mj_ray(m, data, cam_pos, p - cam_pos, _GROUPS, 1, -1, self._hit)
            hits += int(self._hit[0] == geom)
        return hits / len(_OFFSETS)

    def visible(self, data: mujoco.MjData, cam_pos: np.ndarray, cam_R: np.ndarray) -> np.ndarray:
        """Per marker geom: visible (bool)."""
        return np.array(
            [self.share(data, g, cam_pos, cam_R) >= VISIBLE_SHARE for g in self.geoms], dtype=bool
        )
