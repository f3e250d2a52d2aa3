"""Physical plausibility of a body's inertia, judged from its geometry.

Assumption: the body's material lies inside the convex hull ``H`` of its geoms (mesh vertices, or
the corners of a primitive geom's bounding box). For mass ``m``, centre of mass ``c`` and inertia
tensor ``I`` about ``c`` with principal moments ``I_1, I_2, I_3`` about the principal axes
``a_1, a_2, a_3``:

* **bound**: ``I_k = ∫ r_⊥k² dm ≤ m · max_{v ∈ H} r_⊥k(v)²``, with ``r_⊥k`` the distance from the
  axis through ``c`` along ``a_k``. ``r_⊥k²`` is convex, so its maximum over ``H`` is at a vertex:
  the bound is exact to evaluate and no mass distribution inside ``H`` can exceed it;
* **triangle inequality**: ``I_i + I_j − I_k = 2 ∫ x_k² dm ≥ 0`` for every permutation, and every
  ``I_k > 0``.

A body that violates either cannot be a rigid body of that mass inside that shape. A *reference*
inertia is that of the uniform-density solid bounded by a closed triangle mesh, with the body's
mass, about the solid's centroid: :func:`solid_mesh_inertia`, by signed tetrahedra from a point
``o``: ``∫ x xᵀ dV = Σ_t V_t / 20 (a aᵀ + b bᵀ + c cᵀ + s sᵀ)`` over the triangles ``(a, b, c)``
relative to ``o``, with ``s = a + b + c`` and ``V_t = a · (b × c) / 6``; with ``V = Σ_t V_t`` and
``C = (m / V) ∫ x xᵀ dV`` the inertia about ``o`` is ``I = tr(C) 𝟙 − C``. Its moments about any
axis through the centroid are at most those about the parallel axis through ``c`` (parallel-axis
theorem), which the bound above limits, so a body given this tensor at its own centre of mass
passes the check whenever the mesh is its hull.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from wiping.errors import ModelError

#: Relative tolerance of the bound and triangle checks (rounding in model files).
TOLERANCE: float = 1e-6


@dataclass(frozen=True)
class InertiaCheck:
    """The plausibility check of one body.

    Attributes:
        body: body name.
        mass: kg.
        moments: principal moments about the centre of mass, kg m² (MuJoCo's order).
        bounds: ``m max r_⊥k²`` over the hull for each principal axis, kg m².
        triangle_ok: positive moments satisfying the triangle inequality.
    """

    body: str
    mass: float
    moments: tuple[float, float, float]
    bounds: tuple[float, float, float]
    triangle_ok: bool

    @property
    def within_bounds(self) -> bool:
        """Every principal moment at most its bound."""
        return all(
            i <= b * (1.0 + TOLERANCE) for i, b in zip(self.moments, self.bounds, strict=True)
        )

    @property
    def plausible(self) -> bool:
        """Both conditions hold."""
        return self.triangle_ok and self.within_bounds

    @property
    def worst_ratio(self) -> float:
        """Largest ``I_k / bound_k`` (> 1: implausible)."""
        return max(i / b for i, b in zip(self.moments, self.bounds, strict=True))


def _mat(quat: np.ndarray) -> np.ndarray:
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(quat, dtype=float))
    return r.reshape(3, 3)


def geom_points(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """Points whose convex hull contains the geom, in its body's frame: the vertices of a mesh,
    else the 8 corners of the geom's bounding box (``geom_aabb``)."""
    rot, pos = _mat(model.geom_quat[geom_id]), model.geom_pos[geom_id]
    if model.geom_type[geom_id] == mujoco.mjtGeom.mjGEOM_MESH:
        mid = model.geom_dataid[geom_id]
        adr, num = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        local = np.asarray(model.mesh_vert[adr : adr + num], dtype=float)
    else:
        centre, half = model.geom_aabb[geom_id, :3], model.geom_aabb[geom_id, 3:]
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        local = centre + signs * half
    ret: np.ndarray = local @ rot.T + pos
    return ret


def body_points(model: mujoco.MjModel, body_id: int) -> np.ndarray:
    """:func:`geom_points` of every geom of the body, stacked (body frame)."""
    geoms = np.flatnonzero(model.geom_bodyid == body_id)
    if geoms.size == 0:
        raise ModelError(f"body {model.body(body_id).name!r} has no geometry to check against")
    return np.vstack([geom_points(model, int(g)) for g in geoms])


def check_body(model: mujoco.MjModel, body_id: int) -> InertiaCheck:
    """The plausibility check (module docstring) of one body of a compiled model."""
    mass = float(model.body_mass[body_id])
    moments = np.array(model.body_inertia[body_id], dtype=float)
    rot = _mat(model.body_iquat[body_id])  # principal axes (columns) in the body frame
    pts = (body_points(model, body_id) - model.body_ipos[body_id]) @ rot  # principal frame
    sq = pts**2
    bounds = [mass * float(np.max(sq.sum(axis=1) - sq[:, k])) for k in range(3)]
    total = float(moments.sum())
    triangle = bool(
        np.all(moments > 0.0) and np.all(total - 2.0 * moments >= -TOLERANCE * max(total, 1e-12))
    )
    return InertiaCheck(
        body=model.body(body_id).name,
        mass=mass,
        moments=(float(moments[0]), float(moments[1]), float(moments[2])),
        bounds=(bounds[0], bounds[1], bounds[2]),
        triangle_ok=triangle,
    )


def mesh_geom_triangles(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """Triangles (k, 3, 3) of a mesh geom in its body's frame."""
    if model.geom_type[geom_id] != mujoco.mjtGeom.mjGEOM_MESH:
        raise ModelError(f"geom {geom_id} is not a mesh")
    mid = model.geom_dataid[geom_id]
    vadr, vnum = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
    fadr, fnum = model.mesh_faceadr[mid], model.mesh_facenum[mid]
    verts = np.asarray(model.mesh_vert[vadr : vadr + vnum], dtype=float)
    verts = verts @ _mat(model.geom_quat[geom_id]).T + model.geom_pos[geom_id]
    faces = np.asarray(model.mesh_face[fadr : fadr + fnum])
    ret: np.ndarray = verts[faces]
    return ret


def _signed_volumes(tri: np.ndarray) -> np.ndarray:
    vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    volume = float(vol.sum())
    if not volume > 0.0:
        raise ModelError(f"mesh encloses no positive volume (signed volume {volume:g} m^3)")
    ret: np.ndarray = vol
    return ret


def mesh_centroid(triangles: np.ndarray) -> np.ndarray:
    """Centroid of the solid bounded by a closed, outward-oriented triangle mesh (k, 3, 3)."""
    tri = np.asarray(triangles, dtype=float)
    origin = tri.reshape(-1, 3).mean(axis=0)
    tri = tri - origin
    vol = _signed_volumes(tri)
    ret: np.ndarray = origin + (vol[:, None] * tri.sum(axis=1)).sum(axis=0) / (
        4.0 * float(vol.sum())
    )
    return ret


def solid_mesh_inertia(
    triangles: np.ndarray, mass: float, about: np.ndarray | None = None
) -> np.ndarray:
    """Inertia tensor (3 × 3, the mesh's axes) about the point ``about`` (default: the centroid)
    of a uniform solid of mass ``mass`` bounded by the closed, outward-oriented triangle mesh
    ``triangles`` (k, 3, 3).

    Raises:
        ModelError: the mesh encloses no positive volume (open or inward-oriented).
    """
    point = mesh_centroid(triangles) if about is None else np.asarray(about, dtype=float)
    tri = np.asarray(triangles, dtype=float) - point
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    vol = _signed_volumes(tri)
    volume = float(vol.sum())
    s = a + b + c
    second = (
        np.einsum("i,ij,ik->jk", vol, a, a)
        + np.einsum("i,ij,ik->jk", vol, b, b)
        + np.einsum("i,ij,ik->jk", vol, c, c)
        + np.einsum("i,ij,ik->jk", vol, s, s)
    ) / 20.0
    cov = second * (mass / volume)
    ret: np.ndarray = np.trace(cov) * np.eye(3) - cov
    return ret


def principal(tensor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (ascending) and the quaternion (w, x, y, z) of the principal axes of a
    symmetric inertia tensor (a proper rotation)."""
    moments, axes = np.linalg.eigh(np.asarray(tensor, dtype=float))
    if np.linalg.det(axes) < 0.0:
        axes[:, 2] = -axes[:, 2]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(axes).reshape(9))
    return moments, quat


__all__ = [
    "InertiaCheck",
    "body_points",
    "check_body",
    "geom_points",
    "mesh_centroid",
    "mesh_geom_triangles",
    "principal",
    "solid_mesh_inertia",
]
