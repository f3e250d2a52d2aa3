"""The flat sponge (``tool.pad = "flat"``, the default): a 6 cm disc or a 12 × 5 cm face on a
tilt-compliant mount.

The sphere's geoms are removed from the ``sponge`` body and replaced by a ``face`` body below
it, on two sprung hinges through the face's centre (``face_tilt_x``, ``face_tilt_y``: stiffness
``tool.face_tilt_stiffness_nm_per_rad``, range ± ``tool.face_tilt_range_deg``), that carries
small spheres (radius :data:`ELEMENT_RADIUS_M`) whose lowest points lie in the face plane at the
``tool_tip`` site: by ``tool.face_shape`` (:func:`face_layout`) a disc of :data:`DISC_RADIUS_M`
(a centre and six elements on its rim) or a 12 × 5 cm grid of :data:`FACE_GRID`. Each element
touches the table at one point, so a face aligned with the table bears on every element and a
tilted one (beyond the hinges' range) on its edge; the sprung slide ``sponge_joint`` (k_env)
stays the face's compliance along the normal as a whole. The middle element is the geom ``pad`` (the
cell's contract), the others ``pad_1`` ... (:func:`element_names`); the contact sensor
``pad_contact`` sums the contacts of the whole ``face`` body. With
``tool.face_element_stiffness_n_per_m`` > 0 (the default, 400 N/m) each element sits on its own
sprung slide along the face's normal (:func:`_element_body`) and the sensor sums the face's
subtree, so that the face conforms to a curved table. Why this model and what was measured
against the other options: ``docs/simulation.md``, section 3, "The flat sponge".

Face frame (:mod:`wiping.cell.patch`): origin at the face centre, x along the tool's x, y
along the tool's −y, z out of the face (−tool axis): with the face on a table, z is the table's
normal and the table pushes the face along +z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import mujoco
import numpy as np

from wiping.scene.surface import SurfaceParams, surface_height
from wiping.util.validation import check_choice

FACE_BODY = "face"
FACE_JOINTS = ("face_tilt_x", "face_tilt_y")
FACE_HALF_X_M = 0.06
"""Half length of the face along the tool's x (the stroke's direction), m."""
FACE_HALF_Y_M = 0.025
"""Half width of the face, m."""
FACE_GRID = (7, 3)
"""Elements along x and y (21: one per 2 × 2.5 cm of the face)."""
ELEMENT_RADIUS_M = 0.005
FACE_MASS_KG = 0.02
LIMIT_SOLREF = (0.002, 1.0)
"""The hinges' limits (time constant, damping ratio): MuJoCo's default 0.02 s let the light face
pass its 5° limit by 10° under 9 N on its edge (a limit's stiffness scales with the inertia)."""
ARMATURE = 1e-4
"""The hinges' armature, kg m²: with it the limit holds the edge's moment within about 1°."""
FACE_TILT_DAMPING = 0.05
"""Damping of the face's hinges, N m s/rad (damping ratio ≈ 0.5 at the default stiffness)."""
ELEMENT_MASS_KG = 0.001
"""With compliant elements (``tool.face_element_stiffness_n_per_m`` > 0), each one's mass."""
ELEMENT_DAMPING_RATIO = 0.7
ELEMENT_TRAVEL_M = (-0.002, 0.015)
"""The range of an element's slide (+: pushed into the face), m."""


FACE_SHAPES = ("rectangle", "disc")
"""``tool.face_shape``: the 12 × 5 cm rectangle (:data:`FACE_GRID`) or the round face of
:data:`DISC_RADIUS_M` (a centre element and the rings of :data:`DISC_RINGS`)."""
DISC_RADIUS_M = 0.03
"""The round face's radius, m: 6 cm across, the smallest of the round faces (6-8 cm) a wiping
sponge is made in; on the 16 cm wave a 7 cm one leaves the tool axis 5.7° from the normal under
its centre, a 6 cm one 4.85° (``docs/simulation.md``, "The flat sponge")."""
DISC_RINGS = ((1.0, 6),)
"""The disc's rings of elements around its centre: (radius as a fraction of
:data:`DISC_RADIUS_M`, elements on it). One ring of six on the rim, seven elements with the
centre: a tilted disc bears on its rim, and the rim's elements are what it bears on; each element
carries a seventh of the face's load on its own spring. A centre and rings of 6 at 1.5 cm and
12 at 3 cm (19 elements) gave the curved tables' figures within 0.025 N at 1.82 to 1.88 times
the sphere's cost, against 1.30 to 1.48 times for the seven (``docs/simulation.md``, "The flat
sponge")."""


@dataclass(frozen=True)
class FaceLayout:
    """Where a face's elements sit (face frame x, y; row 0 the middle element, geom ``pad``)
    and the outline they stand for: the rectangle of half sides (``half_x``, ``half_y``) or the
    disc of radius ``half_x`` (= ``half_y``)."""

    shape: str
    xy: np.ndarray
    half_x: float
    half_y: float

    @property
    def n(self) -> int:
        """The number of elements."""
        return len(self.xy)

    @property
    def area_m2(self) -> float:
        """The outline's area, m²."""
        if self.shape == "disc":
            return math.pi * self.half_x * self.half_x
        return 4.0 * self.half_x * self.half_y

    @property
    def edges_m(self) -> tuple[float, float]:
        """(e_x, e_y): the distances from the centre to the edges the face tilts over along x
        (the stroke) and along y, m."""
        return self.half_x, self.half_y

    def tilt_stiffness(self, mount: float, element: float) -> tuple[float, float]:
        """The tilt stiffness of the face bearing on a table with all its elements, about its
        y and its x axis (against the moments c_x F_n and c_y F_n), N m/rad: the mount's
        ``mount`` k_m in series with the elements' springs ``element`` k_e side by side,
        k_x = 1 / (1/k_m + 1/(k_e Σ x_i²)) and k_y alike with Σ y_i²; k_m alone with rigid
        elements (``element`` 0). The disc's defaults: 2 N m/rad with 1.08, 0.70 N m/rad."""
        if element == 0.0:
            return mount, mount
        x2, y2 = (float(v) for v in (self.xy * self.xy).sum(axis=0))
        k_x = 1.0 / (1.0 / mount + 1.0 / (element * x2))
        k_y = 1.0 / (1.0 / mount + 1.0 / (element * y2))
        return k_x, k_y


@cache
def face_layout(shape: str = "rectangle") -> FaceLayout:
    """The layout of ``shape`` (:data:`FACE_SHAPES`); ConfigError for another. The default, here
    and in the functions below, is the rectangle (the face of the runs recorded before
    ``tool.face_shape`` existed); :class:`~wiping.scene.tool.ToolParams` defaults to the disc."""
    check_choice("face_shape", shape, FACE_SHAPES)
    if shape == "disc":
        r = DISC_RADIUS_M
        pts = [(0.0, 0.0)]
        for fraction, count in DISC_RINGS:
            pts += [
                (fraction * r * math.cos(a), fraction * r * math.sin(a))
                for a in 2.0 * math.pi * np.arange(count) / count
            ]
        return FaceLayout(shape, np.array(pts), r, r)
    xy = grid_xy(FACE_HALF_X_M, FACE_HALF_Y_M, *FACE_GRID)
    return FaceLayout(shape, xy, FACE_HALF_X_M, FACE_HALF_Y_M)


def grid_xy(half_x: float, half_y: float, nx: int, ny: int) -> np.ndarray:
    """The centres of an ``nx`` × ``ny`` grid of elements whose outer ones lie on the edges of
    the ``2 half_x`` × ``2 half_y`` rectangle, the middle one first, then row by row (along x,
    rows from −y): the rectangle's element order, shape (nx ny, 2), m."""
    xs = np.linspace(-half_x, half_x, nx)
    ys = np.linspace(-half_y, half_y, ny)
    grid = [(x, y) for y in ys for x in xs]
    mid = len(grid) // 2
    return np.array([grid[mid], *(p for i, p in enumerate(grid) if i != mid)])


def element_xy(shape: str = "rectangle") -> np.ndarray:
    """The elements' centres in the face plane (face frame x, y), shape (n, 2), m; row 0 is the
    middle element (geom ``pad``); a copy."""
    return face_layout(shape).xy.copy()


def element_names(n: int | str = "rectangle") -> list[str]:
    """The geom names of ``n`` elements (or of a shape's), in :func:`element_xy`'s order."""
    count = face_layout(n).n if isinstance(n, str) else n
    return ["pad", *(f"pad_{i}" for i in range(1, count))]


def element_count(model: mujoco.MjModel) -> int:
    """The number of elements of the flat face in ``model`` (``pad``, ``pad_1``, ...)."""
    n = 1
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"pad_{n}") >= 0:
        n += 1
    return n


def face_plane_normal(
    surface: SurfaceParams, centre_xy: np.ndarray, yaw: np.ndarray, shape: str = "rectangle"
) -> np.ndarray:
    """The table's normal as a flat face sees it: the normal of the least-squares plane
    z = a + b u + c v through the table's heights under the face's elements (:func:`element_xy`,
    (u, v) in the face frame), the face centred at ``centre_xy`` (shape (T, 2), world x, y) and
    turned by ``yaw`` (shape (T,), rad, about the world's z). With (b, c) turned into the world,
    g = R(yaw) (b, c), the normal is (−g_x, −g_y, 1) / ‖·‖. Where the table is flat over the face
    this is the normal under its centre; on a table curved over the face's length it is the mean
    slope under it, which a rigid face can align with and a point's normal can differ from
    (``docs/simulation.md``, "The flat sponge"). Shape (T, 3)."""
    uv = element_xy(shape)
    fit = np.linalg.pinv(np.column_stack([np.ones(len(uv)), uv]))  # (3, n): (a, b, c) = fit z
    cy, sy = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    x = centre_xy[:, 0, None] + cy * uv[None, :, 0] - sy * uv[None, :, 1]
    y = centre_xy[:, 1, None] + sy * uv[None, :, 0] + cy * uv[None, :, 1]
    coef = np.asarray(surface_height(surface, x, y)) @ fit.T
    b, c = coef[:, 1], coef[:, 2]
    cy, sy = cy[:, 0], sy[:, 0]
    n = np.column_stack([-(cy * b - sy * c), -(sy * b + cy * c), np.ones_like(b)])
    out: np.ndarray = n / np.linalg.norm(n, axis=1)[:, None]
    return out


def face_area_m2(shape: str = "rectangle") -> float:
    """The face's area, m²."""
    return face_layout(shape).area_m2


def _face_body(
    spec: mujoco.MjSpec, tip_z: float, stiffness: float, range_rad: float, layout: FaceLayout
) -> mujoco.MjsBody:
    sponge = spec.body("sponge")
    face = sponge.add_body(name=FACE_BODY, pos=[0.0, 0.0, tip_z])
    face.mass = FACE_MASS_KG
    face.ipos = [0.0, 0.0, -ELEMENT_RADIUS_M]
    ixx = FACE_MASS_KG * (2.0 * layout.half_y) ** 2 / 12.0
    iyy = FACE_MASS_KG * (2.0 * layout.half_x) ** 2 / 12.0
    face.inertia = [ixx, iyy, ixx + iyy]
    face.explicitinertial = True
    for name, axis in zip(FACE_JOINTS, ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), strict=True):
        face.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=axis,
            stiffness=[stiffness, 0.0, 0.0],
            damping=[FACE_TILT_DAMPING, 0.0, 0.0],
            range=[-range_rad, range_rad],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            armature=ARMATURE,
            solref_limit=list(LIMIT_SOLREF),
        )
    return face


def _element_body(
    face: mujoco.MjsBody, i: int, pos: list[float], stiffness: float, gravity: float
) -> mujoco.MjsBody:
    """Element ``i``'s own body on a sprung slide along the face's normal (compliant elements),
    its spring pre-loaded by the element's weight (``springref = m g / k``: with the tool
    pointing down it hangs at 0, as the sponge does)."""
    body = face.add_body(name=f"face_element_{i}", pos=pos)
    body.mass = ELEMENT_MASS_KG
    body.ipos = [0.0, 0.0, -ELEMENT_RADIUS_M]  # the sphere's centre
    body.inertia = [1e-8, 1e-8, 1e-8]
    body.explicitinertial = True
    damping = 2.0 * ELEMENT_DAMPING_RATIO * math.sqrt(stiffness * ELEMENT_MASS_KG)
    body.add_joint(
        name=f"face_element_slide_{i}",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0.0, 0.0, -1.0],  # toward the flange: + is pushed into the face
        stiffness=[stiffness, 0.0, 0.0],
        springref=ELEMENT_MASS_KG * gravity / stiffness,
        damping=[damping, 0.0, 0.0],
        range=list(ELEMENT_TRAVEL_M),
        limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        armature=ARMATURE,
    )
    return body


def add_flat_pad(
    spec: mujoco.MjSpec,
    pad: mujoco.MjsGeom,
    tip_z: float,
    stiffness: float,
    range_deg: float,
    element_stiffness: float = 0.0,
    shape: str = "rectangle",
    gravity: float = 9.81,
) -> float:
    """Replace the spherical ``pad`` (its collision geom ``pad``, with the contact parameters
    already written) by the face (module docstring); ``tip_z`` is the ``tool_tip`` site's height
    in the sponge body, which moves to the face's centre. ``element_stiffness`` > 0 (N/m) puts
    each element on its own sprung slide along the face's normal (:func:`_element_body`), so that
    the face conforms to a curved table; the contact sensor then sums the face's subtree.
    ``shape``: the face's outline and elements (:func:`face_layout`). Returns the mass the face
    hangs below the sponge (its own and its elements' bodies), kg, for the sponge's pre-load;
    ``gravity`` (m/s²) pre-loads the elements' springs.

    Each element's contact takes the pad's ``solimp`` with dmin divided by the number of
    elements: n parallel soft contacts of impedance d act like one of n d / (1 + (n − 1) d) (as
    the height field's coincident contacts do, :data:`wiping.scene.builder.HFIELD_DMIN_DIVISOR`),
    which with the pad's dmin 0.05 on 21 elements is 0.51 and made the face pop off the table
    while sliding (normal-force RMS 1-2 N on ``steep_tilt``)."""
    layout = face_layout(shape)
    face = _face_body(spec, tip_z, stiffness, math.radians(range_deg), layout)
    attrs = {
        "contype": pad.contype,
        "conaffinity": pad.conaffinity,
        "condim": pad.condim,
        "priority": pad.priority,
        "friction": list(pad.friction),
        "solimp": [pad.solimp[0] / layout.n, *list(pad.solimp)[1:]],
        "solref": list(pad.solref),
        "group": pad.group,
        "rgba": list(pad.rgba),
    }
    for name in ("pad", "pad_visual"):
        spec.delete(spec.geom(name))
    spec.delete(spec.site("tool_tip"))
    r = ELEMENT_RADIUS_M
    for i, (name, (x, y)) in enumerate(zip(element_names(layout.n), layout.xy, strict=True)):
        holder, at = face, [x, -y, -r]
        if element_stiffness > 0.0:
            holder = _element_body(face, i, [x, -y, 0.0], element_stiffness, gravity)
            at = [0.0, 0.0, -r]
        holder.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[r, 0.0, 0.0],
            pos=at,
            density=0.0,
            **attrs,
        )
    disc = layout.shape == "disc"
    hx, hy = layout.half_x + r, layout.half_y + r
    face.add_geom(
        name="pad_visual",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER if disc else mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, 0.006, 0.0] if disc else [hx, hy, 0.006],
        pos=[0.0, 0.0, -0.008],
        contype=0,
        conaffinity=0,
        group=2,
        density=0.0,
        material="tool_sponge_pad",
    )
    face.add_site(name="tool_tip", pos=[0.0, 0.0, 0.0], size=[0.005, 0, 0], group=4)
    sensor = spec.sensor("pad_contact")
    sensor.objtype = (
        mujoco.mjtObj.mjOBJ_XBODY if element_stiffness > 0.0 else mujoco.mjtObj.mjOBJ_BODY
    )
    sensor.objname = FACE_BODY
    return FACE_MASS_KG + (layout.n * ELEMENT_MASS_KG if element_stiffness > 0.0 else 0.0)


__all__ = [
    "DISC_RADIUS_M",
    "DISC_RINGS",
    "ELEMENT_RADIUS_M",
    "FACE_BODY",
    "FACE_GRID",
    "FACE_HALF_X_M",
    "FACE_HALF_Y_M",
    "FACE_JOINTS",
    "FACE_SHAPES",
    "FaceLayout",
    "add_flat_pad",
    "element_count",
    "element_names",
    "element_xy",
    "face_area_m2",
    "face_layout",
    "face_plane_normal",
    "grid_xy",
]
