"""MuJoCo model geometry as Rerun archetypes: what a recording draws, and where.

A MuJoCo model becomes a two-level tree of entities under ``world/bodies``::

    world/bodies/<body>           Transform3D of the body in the world frame (MuJoCo ``xpos``,
                                  ``xquat``); the recorder logs it once, static, for bodies
                                  welded to the world, and per display frame for moving ones
    world/bodies/<body>/<geom>    static Transform3D of the geom in its body frame (MuJoCo
                                  ``geom_pos``, ``geom_quat``) and its shape in the geom frame

so the viewer composes the body pose with the geom pose, as MuJoCo does. Body 0 is
``world/bodies/world``; an unnamed body is ``body<id>``, an unnamed geom ``geom<id>``
(:func:`entity_name`). Shapes: boxes -> ``Boxes3D``, spheres and ellipsoids -> ``Ellipsoids3D``,
capsules -> ``Capsules3D``, cylinders -> ``Cylinders3D``, planes -> a 1 mm thick box, height fields
and meshes -> ``Mesh3D`` (:func:`model_geometry`).

Nothing here logs: the functions return Rerun archetypes and NumPy arrays, which
:mod:`wiping.viz.recorder` sends.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import rerun as rr

#: The root entity: the world frame (z up).
WORLD = "world"
#: Parent of one entity per MuJoCo body.
BODIES = "world/bodies"

#: Half extent [m] drawn for an infinite MuJoCo plane (size 0).
PLANE_INFINITE_HALF = 2.0
#: Half thickness [m] of the box drawn for a plane (its top face is the plane).
PLANE_HALF_THICKNESS = 5e-4

_NAME_RE = re.compile(r"[^A-Za-z0-9_.\-]")


def entity_name(name: str, fallback: str) -> str:
    """A MuJoCo name as one entity-path part.

    Args:
        name: The MuJoCo name (may be empty).
        fallback: The part to use for an empty name, e.g. ``"body3"``.

    Returns:
        ``name`` with every character outside ``[A-Za-z0-9_.-]`` replaced by ``_``, or
        ``fallback`` if ``name`` is empty.
    """
    return _NAME_RE.sub("_", name) if name else fallback


def body_path(model: mujoco.MjModel, body_id: int) -> str:
    """The entity path of a body.

    Args:
        model: The model.
        body_id: The body's id.

    Returns:
        ``world/bodies/<body name>`` (``world/bodies/world`` for body 0, ``.../body<id>`` for an
        unnamed body).
    """
    return f"{BODIES}/{entity_name(model.body(body_id).name, f'body{body_id}')}"


@dataclass(frozen=True)
class GeomEntity:
    """One geom as Rerun data.

    Attributes:
        path: Entity path, ``world/bodies/<body>/<geom>``.
        body: Id of the body the geom belongs to.
        geom: The geom's id.
        transform: The geom's pose in its body frame (MuJoCo ``geom_pos``, ``geom_quat``).
        shape: The Rerun archetype of the shape, in the geom frame.
    """

    path: str
    body: int
    geom: int
    transform: rr.Transform3D
    shape: Any


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Reorder quaternions from MuJoCo's (w, x, y, z) to Rerun's (x, y, z, w).

    Args:
        q: Quaternions along the last axis, shape (..., 4).

    Returns:
        A new float array of the same shape.
    """
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def geom_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """The colour MuJoCo draws a geom with.

    Args:
        model: The model.
        geom_id: The geom's id.

    Returns:
        RGBA in [0, 1]: the material's if the geom has a material and its own rgba is MuJoCo's
        default (0.5, 0.5, 0.5, 1), else the geom's own.
    """
    rgba = np.array(model.geom_rgba[geom_id], dtype=float)
    mat = int(model.geom_matid[geom_id])
    if mat >= 0 and np.allclose(rgba, (0.5, 0.5, 0.5, 1.0)):
        rgba = np.array(model.mat_rgba[mat], dtype=float)
    return rgba


def _rgba8(rgba: np.ndarray) -> list[int]:
    return [round(255.0 * float(np.clip(c, 0.0, 1.0))) for c in rgba]


def _vertex_normals(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of a triangle mesh (unit length; zero for isolated vertices)."""
    v0, v1, v2 = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    fn = np.cross(v1 - v0, v2 - v0)
    vn = np.zeros_like(verts)
    for k in range(3):
        np.add.at(vn, faces[:, k], fn)
    norm = np.linalg.norm(vn, axis=1, keepdims=True)
    ret: np.ndarray = np.divide(vn, norm, out=np.zeros_like(vn), where=norm > 0)
    return ret


def hfield_mesh(model: mujoco.MjModel, hfield_id: int) -> tuple[np.ndarray, np.ndarray]:
    """The top surface of a height field as a triangle mesh, in the geom frame.

    MuJoCo's convention: ``hfield_size = (sx, sy, sz, base)``, elevation data normalised to
    [0, 1], row ``r`` at ``y = -sy + 2 sy r/(nrow-1)``, column ``c`` at
    ``x = -sx + 2 sx c/(ncol-1)``, height ``z = sz * data[r, c]``.

    Args:
        model: The model.
        hfield_id: The height field's id (``geom_dataid`` of an hfield geom).

    Returns:
        ``(vertices, triangles)``: float (nrow*ncol, 3) and uint32 (2(nrow-1)(ncol-1), 3); the
        triangles wind counter-clockwise seen from +z.
    """
    nrow = int(model.hfield_nrow[hfield_id])
    ncol = int(model.hfield_ncol[hfield_id])
    adr = int(model.hfield_adr[hfield_id])
    sx, sy, sz, _ = (float(v) for v in model.hfield_size[hfield_id])
    data = np.asarray(model.hfield_data[adr : adr + nrow * ncol], dtype=float).reshape(nrow, ncol)
    xs = np.linspace(-sx, sx, ncol)
    ys = np.linspace(-sy, sy, nrow)
    X, Y = np.meshgrid(xs, ys)
    verts = np.stack([X.ravel(), Y.ravel(), sz * data.ravel()], axis=1)
    r, c = np.meshgrid(np.arange(nrow - 1), np.arange(ncol - 1), indexing="ij")
    a = (r * ncol + c).ravel()
    b, d, e = a + 1, a + ncol + 1, a + ncol
    tris = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, e], 1)]).astype(np.uint32)
    return verts, tris


def _mesh_arrays(model: mujoco.MjModel, mesh_id: int) -> tuple[np.ndarray, np.ndarray]:
    va, vn = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
    fa, fnum = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
    verts = np.asarray(model.mesh_vert[va : va + vn], dtype=float)
    faces = np.asarray(model.mesh_face[fa : fa + fnum], dtype=np.uint32)
    return verts, faces


def _shape(model: mujoco.MjModel, g: int, color: list[int]) -> Any | None:
    """The Rerun archetype of geom ``g`` in its own frame (None for unsupported types)."""
    gt = mujoco.mjtGeom
    typ = int(model.geom_type[g])
    size = np.asarray(model.geom_size[g], dtype=float)
    solid = rr.components.FillMode.Solid
    if typ == gt.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode=solid)
    if typ == gt.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode=solid)
    if typ == gt.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode=solid)
    if typ == gt.mjGEOM_CAPSULE:
        # MuJoCo's capsule is centred on its frame; Rerun's runs from its origin along +z.
        r, h = size[0], size[1]
        return rr.Capsules3D(
            lengths=[2.0 * h],
            radii=[r],
            translations=[[0.0, 0.0, -h]],
            colors=[color],
            fill_mode=solid,
        )
    if typ == gt.mjGEOM_CYLINDER:
        return rr.Cylinders3D(
            lengths=[2.0 * size[1]], radii=[size[0]], colors=[color], fill_mode=solid
        )
    if typ == gt.mjGEOM_PLANE:
        hx = size[0] if size[0] > 0 else PLANE_INFINITE_HALF
        hy = size[1] if size[1] > 0 else PLANE_INFINITE_HALF
        return rr.Boxes3D(
            half_sizes=[[hx, hy, PLANE_HALF_THICKNESS]],
            centers=[[0.0, 0.0, -PLANE_HALF_THICKNESS]],
            colors=[color],
            fill_mode=solid,
        )
    if typ in (gt.mjGEOM_HFIELD, gt.mjGEOM_MESH):
        data_id = int(model.geom_dataid[g])
        if data_id < 0:
            return None
        if typ == gt.mjGEOM_HFIELD:
            verts, faces = hfield_mesh(model, data_id)
        else:
            verts, faces = _mesh_arrays(model, data_id)
        return rr.Mesh3D(
            vertex_positions=verts,
            triangle_indices=faces,
            vertex_normals=_vertex_normals(verts, faces),
            albedo_factor=color,
        )
    return None


def model_geometry(model: mujoco.MjModel, groups: Sequence[int] = (0, 1, 2)) -> list[GeomEntity]:
    """Every drawable geom of a model, as Rerun data.

    Geoms with alpha 0 and types Rerun has no shape for (SDF) are skipped, and so are geoms
    outside ``groups`` (by default the collision-only group 3, MuJoCo's convention). Capsules are
    shifted by minus their half length along z (Rerun's capsule starts at its origin), planes are
    a 1 mm thick box (:data:`PLANE_INFINITE_HALF` half extent when infinite), colours come from
    :func:`geom_rgba`. Two geoms that would share a path get the second's id appended.

    Args:
        model: The model.
        groups: The ``geom_group`` values to draw.

    Returns:
        One :class:`GeomEntity` per drawn geom, in geom id order.
    """
    wanted = {int(gr) for gr in groups}
    out: list[GeomEntity] = []
    used: set[str] = set()
    for g in range(model.ngeom):
        if int(model.geom_group[g]) not in wanted:
            continue
        rgba = geom_rgba(model, g)
        if rgba[3] <= 0.0:
            continue
        shape = _shape(model, g, _rgba8(rgba))
        if shape is None:
            continue
        body = int(model.geom_bodyid[g])
        path = f"{body_path(model, body)}/{entity_name(model.geom(g).name, f'geom{g}')}"
        if path in used:
            path = f"{path}_{g}"
        used.add(path)
        transform = rr.Transform3D(
            translation=np.asarray(model.geom_pos[g], dtype=float),
            quaternion=rr.Quaternion(xyzw=wxyz_to_xyzw(model.geom_quat[g])),
        )
        out.append(GeomEntity(path=path, body=body, geom=g, transform=transform, shape=shape))
    return out


def moving_bodies(model: mujoco.MjModel) -> np.ndarray:
    """The bodies whose pose can change during a run.

    Args:
        model: The model.

    Returns:
        Ids (ascending, ``intp``) of the bodies with a joint on their path to the world
        (``body_weldid`` not 0) or a mocap body on that path.
    """
    ids = []
    for b in range(1, model.nbody):
        k, moves = b, int(model.body_weldid[b]) != 0
        while not moves and k > 0:
            moves = int(model.body_mocapid[k]) >= 0
            k = int(model.body_parentid[k])
        if moves:
            ids.append(b)
    return np.asarray(ids, dtype=np.intp)


def posed_bodies(model: mujoco.MjModel, geoms: Iterable[GeomEntity]) -> np.ndarray:
    """The moving bodies that carry drawn geometry: the ones a recording logs poses of.

    Args:
        model: The model.
        geoms: The drawn geoms (:func:`model_geometry`).

    Returns:
        Body ids, ascending (``intp``).
    """
    with_geom = {ge.body for ge in geoms}
    return np.asarray([b for b in moving_bodies(model) if b in with_geom], dtype=np.intp)
