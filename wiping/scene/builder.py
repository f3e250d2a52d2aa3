"""Build the wiping cell's MuJoCo model from parameters.

Composition (the single source of truth for every scene; ``models/scene*.xml`` are generated from it
by ``python -m wiping.scene``):

1. ``models/world.xml`` (floor, lights, pedestal), the robot's MJCF (``RobotSpec.mjcf()`` of the
   registered robot, :mod:`wiping.scene.robots`) and ``models/tool.xml`` are merged as XML: the
   tool's ``tool`` body is placed in the body holding the robot's attachment site
   (``RobotSpec.attachment_site``, same pose), and the defaults, assets, actuators, sensors and
   keyframes are concatenated. (``MjSpec.attach`` with an empty name prefix
   would do the same but prints a warning on every build; the contract fixes the names, so the
   merge is done here.)
2. The merged XML is parsed with :meth:`mujoco.MjSpec.from_string`, then edited through ``MjSpec``:
   sponge stiffness ``k_env`` and damping, pad radius, friction μ and contact ``solimp``/``solref``,
   time step, the table body with its ``surface`` geom (box for flat/tilted, cylinder primitive for
   the cylinder, height field for the sinusoid and the bowl, see :mod:`wiping.scene.surface`),
   optional mocap markers with the tutor's hand, an optional fixed camera
   (:mod:`wiping.scene.camera`), and the ``home`` keyframe
   (arm ``RobotSpec.home``, sponge 0).

Names the rest of the package relies on are module constants (``TOOL_BODY``, ``FT_SITE``, ...).
"""

from __future__ import annotations

import argparse
import copy
import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from wiping.errors import ConfigError, ModelError
from wiping.scene.camera import CameraParams, add_camera
from wiping.scene.robots import MODELS_DIR, get_robot
from wiping.scene.surface import HFIELD_KINDS, SurfaceParams, hfield_spacing, surface_height
from wiping.scene.tool import ToolParams, configure_tool
from wiping.util.resources import checkout_dir
from wiping.util.validation import check_positive

WORLD_XML: Path = MODELS_DIR / "world.xml"
TOOL_XML: Path = MODELS_DIR / "tool.xml"

TOOL_BODY = "tool"
FT_SITE = "ft_site"
FT_FORCE_SENSOR = "ft_force"
FT_TORQUE_SENSOR = "ft_torque"
PAD_CONTACT_SENSOR = "pad_contact"
TCP_SITE = "tcp"
TABLE_BODY = "table"
SURFACE_GEOM = "surface"
SURFACE_HFIELD = "surface_hfield"
MARKER_BODIES: tuple[str, str] = ("marker1", "marker2")
HOME_KEY = "home"
DEFAULT_TIMESTEP_S = 0.001
"""Physics step of a scene built without an explicit one (the static scene files)."""

#: Half extents of the table top (x, y) and half thickness of the box top, m. ``TABLE_HALF_X_M`` is
#: the height fields' half length along x (their grid's spacing follows from it).
TABLE_HALF_X_M = 0.30
TABLE_HALF_Y_M = 0.35
BOARD_HALF_X_M = 0.25
"""Half length of a box table (flat or tilted) along its slope, m. It covers the longest stroke
(``task.stroke_m`` ≤ 0.2 m) with the pad. Tilted by θ about the work point, the board's edge toward
the robot rises by this length times sin θ: with 0.30 m the 20° board's near edge sat 0.10 m above
the work point at 0.27 m from the base, where the LWR 4+'s forearm struck it at the far end of the
stroke; with 0.25 m nothing but the pad touches it up to 20° (at 25° the LWR 4+'s link 3 still
does)."""
TABLE_HALF_THICKNESS_M = 0.02
#: Height-field base thickness below its lowest point, m.
HFIELD_BASE_M = 0.02
#: The sphere-height-field collider reports one contact per grid prism touching the pad, and the
#: prisms sharing the nearest vertex report the same point: typically 6-10 coincident contacts.
#: N parallel soft contacts of impedance d act like one of d_eff = N d / (1 + (N - 1) d), which
#: for d = 0.1, N = 8 is 0.47 and brings back the popping that a small dmin removes on the box
#: (measured with the earlier dmin 0.1: 96.9 % contact and 25 N spikes sliding at 0.38 m/s). The
#: height-field geom therefore takes over the pad's contact parameters (priority 2 > the pad's 1,
#: same friction and solref) with dmin divided by this number, so that d_eff ≈ N d ≈ dmin while
#: d is small (0.092 for dmin 0.1, 0.048 for the default 0.05; then 100 % contact, no spikes).
HFIELD_DMIN_DIVISOR = 8.0
#: Where the markers start (out of the way), m.
MARKER_START: tuple[tuple[float, float, float], tuple[float, float, float]] = (
    (0.55, 0.45, 0.75),
    (0.55, -0.45, 0.75),
)
MARKER_RADIUS_M = 0.02
MARKER_RGBA: tuple[tuple[float, float, float, float], tuple[float, float, float, float]] = (
    (0.9, 0.12, 0.12, 1.0),
    (0.12, 0.3, 0.9, 1.0),
)
"""Opaque, saturated red (``marker1``) and blue (``marker2``): what the camera's tracker finds."""
HAND_BODY = "hand"
"""The tutor's hand (a mocap body in scenes with markers): skin-coloured, for the camera to see
and the tracker to ignore; :data:`HAND_OFFSET_M` from the upper marker, away from the robot."""
HAND_OFFSET_M: tuple[float, float, float] = (0.065, 0.0, 0.02)
HAND_HALF_SIZE_M: tuple[float, float, float] = (0.04, 0.03, 0.012)
HAND_RGBA: tuple[float, float, float, float] = (0.86, 0.66, 0.52, 1.0)


@dataclass(frozen=True)
class SceneParams:
    """Everything that defines one wiping scene.

    Attributes:
        robot: a registered robot (:func:`~wiping.scene.robots.robot_names`: ``"iiwa14"``,
            ``"lwr4"``, ``"panda"``, ...).
        surface: the table top (:class:`~wiping.scene.surface.SurfaceParams`).
        tool: the sponge and pad (:class:`~wiping.scene.tool.ToolParams`).
        markers: add the mocap marker bodies ``marker1``, ``marker2`` and the tutor's ``hand``
            (gesture coaching).
        camera: add the fixed camera :data:`~wiping.scene.camera.CAMERA_NAME` (or ``None``).
    """

    robot: str = "iiwa14"
    surface: SurfaceParams = field(default_factory=SurfaceParams)
    tool: ToolParams = field(default_factory=ToolParams)
    markers: bool = False
    camera: CameraParams | None = None

    def __post_init__(self) -> None:
        get_robot(self.robot)
        if not isinstance(self.surface, SurfaceParams):
            raise ConfigError(f"surface must be a SurfaceParams, got {type(self.surface).__name__}")
        if not isinstance(self.tool, ToolParams):
            raise ConfigError(f"tool must be a ToolParams, got {type(self.tool).__name__}")
        if not isinstance(self.markers, bool):
            raise ConfigError(f"markers must be a bool, got {self.markers!r}")
        if self.camera is not None and not isinstance(self.camera, CameraParams):
            raise ConfigError(f"camera must be a CameraParams, got {type(self.camera).__name__}")

    @property
    def work_point(self) -> np.ndarray:
        """``(x_w, y_w, h)``: centre of the stroke on the table top, m."""
        return self.surface.work_point


# --------------------------------------------------------------------------------------------------
# XML composition


_MERGED_SECTIONS = ("asset", "worldbody", "actuator", "sensor", "keyframe", "contact")


def _section(root: ET.Element, tag: str) -> ET.Element:
    """The root's ``<tag>`` element, created when missing."""
    found = root.find(tag)
    return found if found is not None else ET.SubElement(root, tag)


def _merge_into(root: ET.Element, other: ET.Element) -> None:
    """Append ``other``'s defaults and the children of its merged sections to ``root``."""
    for default in other.findall("default"):
        _section(root, "default").extend(copy.deepcopy(list(default)))
    for tag in _MERGED_SECTIONS:
        for sec in other.findall(tag):
            _section(root, tag).extend(copy.deepcopy(list(sec)))


def _place_tool(robot_root: ET.Element, tool_root: ET.Element, attachment_site: str) -> None:
    """Put the tool's top body into the body holding ``attachment_site``, at the site's pose."""
    parent_of = {child: parent for parent in robot_root.iter() for child in parent}
    site = next(
        (s for s in robot_root.iter("site") if s.get("name") == attachment_site),
        None,
    )
    if site is None:
        raise ModelError(f"robot model has no site {attachment_site!r}")
    tool_wb = tool_root.find("worldbody")
    tool_body = None if tool_wb is None else tool_wb.find("body")
    if tool_body is None or tool_body.get("name") != TOOL_BODY:
        raise ModelError(f"tool model must have a top-level body {TOOL_BODY!r}")
    body = copy.deepcopy(tool_body)
    if body.get("pos") or body.get("quat"):
        raise ModelError(f"the {TOOL_BODY!r} body in the tool model must sit at its origin")
    for attr in ("pos", "quat"):
        value = site.get(attr)
        if value is not None:
            body.set(attr, value)
    parent_of[site].append(body)


@functools.lru_cache(maxsize=16)
def _composed_xml(robot_mjcf: str, attachment_site: str) -> str:
    """World + robot (its MJCF text) + tool as one MJCF string (pure function of the arguments and
    the files; cached)."""
    world = ET.parse(WORLD_XML).getroot()
    try:
        robot = ET.fromstring(robot_mjcf)
    except ET.ParseError as exc:
        raise ModelError(f"robot MJCF is not valid XML: {exc}") from exc
    tool = ET.parse(TOOL_XML).getroot()
    for part in (robot, tool):
        compiler = part.find("compiler")
        if compiler is None or compiler.get("angle") != "radian":
            raise ModelError('every model file must declare <compiler angle="radian" .../>')
    _place_tool(robot, tool, attachment_site)
    for default in tool.findall("default"):
        _section(robot, "default").extend(copy.deepcopy(list(default)))
    for tag in ("asset", "sensor"):
        for sec in tool.findall(tag):
            _section(robot, tag).extend(copy.deepcopy(list(sec)))
    _merge_into(world, robot)
    world.set("model", f"wiping_{robot.get('model', 'robot')}")
    return ET.tostring(world, encoding="unicode")


# --------------------------------------------------------------------------------------------------
# Spec edits


def _quat_about_y(angle_rad: float) -> list[float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle_rad`` about +y."""
    return [math.cos(angle_rad / 2.0), 0.0, math.sin(angle_rad / 2.0), 0.0]


_TOP_CONTACT = {"contype": 1, "conaffinity": 3, "condim": 3}
"""Collision attributes of the ``surface`` geom, whatever its kind."""


def _add_table(spec: mujoco.MjSpec, params: SceneParams) -> None:
    """Table body ``table`` with the ``surface`` geom (formulas in :mod:`wiping.scene.surface`):
    a height field, a cylinder or a box by the surface's kind, on a frame but the cylinder."""
    surface = params.surface
    xw, yw, _ = surface.work_point
    table = spec.worldbody.add_body(name=TABLE_BODY, pos=[xw, yw, 0.0])
    material = spec.add_material(name="table_top", rgba=[0.82, 0.8, 0.76, 1.0])
    material.reflectance = 0.05
    spec.add_material(name="table_frame", rgba=[0.35, 0.3, 0.26, 1.0])
    if surface.kind in HFIELD_KINDS:
        hx = TABLE_HALF_X_M
        bottom = _add_hfield_top(spec, table, surface, params.tool)
    elif surface.kind == "cylinder":
        _add_cylinder_top(table, surface)
        return  # a drum standing on the floor: no apron, no legs
    else:
        hx = BOARD_HALF_X_M
        bottom = _add_board_top(table, surface)
    _add_table_frame(spec, table, hx, bottom)


def _add_hfield_top(
    spec: mujoco.MjSpec, table: mujoco.MjsBody, surface: SurfaceParams, tool: ToolParams
) -> float:
    """The height-field top (the sinusoid, the bowl): the ``surface_hfield`` asset sampled from
    :func:`~wiping.scene.surface.surface_height` and its geom, which takes over the pad's contact
    parameters with dmin divided by :data:`HFIELD_DMIN_DIVISOR`. Returns the height field's
    bottom (world z), m."""
    xw, yw, _ = surface.work_point
    hx, hy = TABLE_HALF_X_M, TABLE_HALF_Y_M
    delta = hfield_spacing(surface)
    ncol = 2 * math.ceil(hx / delta) + 1
    nrow = 2 * math.ceil(hy / delta) + 1
    # Row r is y = (2 r/(nrow-1) - 1) hy, column c is x = (2 c/(ncol-1) - 1) hx (geom frame).
    gx = xw + np.linspace(-hx, hx, ncol)
    gy = yw + np.linspace(-hy, hy, nrow)
    z = surface_height(surface, gx[None, :], gy[:, None])
    zmin, zmax = float(z.min()), float(z.max())
    span = max(zmax - zmin, 1e-6)
    spec.add_hfield(
        name=SURFACE_HFIELD,
        size=[hx, hy, span, HFIELD_BASE_M],
        nrow=nrow,
        ncol=ncol,
        userdata=((z - zmin) / span).ravel().tolist(),
    )
    solimp = list(tool.contact_solimp)
    solimp[0] /= HFIELD_DMIN_DIVISOR
    table.add_geom(
        name=SURFACE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname=SURFACE_HFIELD,
        pos=[0.0, 0.0, zmin],
        material="table_top",
        priority=2,
        friction=[tool.friction, 0.005, 0.0001],
        solref=list(tool.contact_solref),
        solimp=solimp,
        **_TOP_CONTACT,
    )
    return zmin - HFIELD_BASE_M


def _add_cylinder_top(table: mujoco.MjsBody, surface: SurfaceParams) -> None:
    """The cylinder top: a cylinder primitive (sphere-cylinder contact is exact, with the pad's
    own contact parameters as on the box), its axis (geom z) along world y, its top at the work
    point."""
    h = surface.work_point[2]
    radius = surface.radius_m
    table.add_geom(
        name=SURFACE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[radius, TABLE_HALF_Y_M, 0.0],
        pos=[0.0, 0.0, h - radius],
        quat=[math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0],
        material="table_top",
        **_TOP_CONTACT,
    )


def _add_board_top(table: mujoco.MjsBody, surface: SurfaceParams) -> float:
    """The box board (flat, or tilted about y through the work point, whose top it touches).
    Returns its lowest point (world z), m."""
    h = surface.work_point[2]
    hx, hy, ht = BOARD_HALF_X_M, TABLE_HALF_Y_M, TABLE_HALF_THICKNESS_M
    theta = math.radians(surface.tilt_deg) if surface.kind == "tilted" else 0.0
    normal = np.array([math.sin(theta), 0.0, math.cos(theta)])
    centre = np.array([0.0, 0.0, h]) - ht * normal
    table.add_geom(
        name=SURFACE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, ht],
        pos=centre.tolist(),
        quat=_quat_about_y(theta),
        material="table_top",
        **_TOP_CONTACT,
    )
    ret: float = h - hx * math.sin(theta) - 2.0 * ht * math.cos(theta)
    return ret


def _add_table_frame(spec: mujoco.MjSpec, table: mujoco.MjsBody, hx: float, bottom: float) -> None:
    """What only shows below a top of half length ``hx`` whose lowest point is at ``bottom``:
    an apron just under it and four legs down to the floor (none if the apron is that low)."""
    hy = TABLE_HALF_Y_M
    floor_z = float(spec.geom("floor").pos[2])
    visual = {"contype": 0, "conaffinity": 0, "group": 2, "material": "table_frame"}
    apron_top = bottom - 0.005
    table.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx - 0.02, hy - 0.02, 0.03],
        pos=[0.0, 0.0, apron_top - 0.03],
        **visual,
    )
    leg_half = 0.5 * (apron_top - 0.06 - floor_z)
    if leg_half > 0.0:
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                table.add_geom(
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    size=[0.025, 0.025, leg_half],
                    pos=[sx * (hx - 0.05), sy * (hy - 0.05), floor_z + leg_half],
                    **visual,
                )


def _add_markers(spec: mujoco.MjSpec) -> None:
    for name, pos, rgba in zip(MARKER_BODIES, MARKER_START, MARKER_RGBA, strict=True):
        body = spec.worldbody.add_body(name=name, pos=list(pos), mocap=True)
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[MARKER_RADIUS_M, 0.0, 0.0],
            rgba=list(rgba),
            contype=0,
            conaffinity=0,
            group=2,
        )
    start = np.add(MARKER_START[0], HAND_OFFSET_M)
    hand = spec.worldbody.add_body(name=HAND_BODY, pos=start.tolist(), mocap=True)
    hand.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(HAND_HALF_SIZE_M),
        rgba=list(HAND_RGBA),
        contype=0,
        conaffinity=0,
        group=2,
    )


def build_spec(params: SceneParams, timestep_s: float = DEFAULT_TIMESTEP_S) -> mujoco.MjSpec:
    """The uncompiled :class:`mujoco.MjSpec` of the scene (see the module docstring).

    Args:
        params: the scene.
        timestep_s: the physics time step, s, > 0 (the cell passes ``1 / control.physics_hz``).
    """
    check_positive("timestep_s", timestep_s)
    robot = get_robot(params.robot)
    try:
        spec = mujoco.MjSpec.from_string(_composed_xml(robot.mjcf(), robot.attachment_site))
    except ValueError as exc:  # mujoco reports parse errors as ValueError, over several lines
        message = " ".join(str(exc).split())  # on one line
        raise ModelError(
            f"cannot parse the scene with mujoco {mujoco.__version__} (the models need "
            f"mujoco>=3.3.5): {message}"
        ) from exc
    spec.option.timestep = timestep_s
    configure_tool(spec, params.tool)
    _add_table(spec, params)
    if params.markers:
        _add_markers(spec)
    if params.camera is not None:
        add_camera(spec, params.camera)
    key = spec.key(HOME_KEY)
    key.qpos = [*robot.home, *[0.0] * (len(spec.joints) - len(robot.home))]  # the tool's at 0
    key.ctrl = [0.0] * robot.ndof
    return spec


def build_model(
    params: SceneParams, timestep_s: float = DEFAULT_TIMESTEP_S, *, visual: bool = True
) -> mujoco.MjModel:
    """Compile the scene described by ``params`` (keyframe ``home``: arm at ``RobotSpec.home``,
    sponge at 0); ``timestep_s`` as in :func:`build_spec`; ``visual=False``: without the geoms
    that only show (:func:`strip_visual`)."""
    spec = build_spec(params, timestep_s)
    if not visual:
        strip_visual(spec)  # MuJoCo's discardvisual
    try:
        return spec.compile()
    except ValueError as exc:  # mujoco reports compile errors as ValueError
        raise ModelError(f"cannot compile the scene: {exc}") from exc


def strip_visual(spec: mujoco.MjSpec) -> None:
    """Have the compiler leave out what only shows: MuJoCo's ``discardvisual``.

    A geom with ``contype = conaffinity = 0`` takes part in no collision, but MuJoCo still places
    it at every kinematics call and looks at it in every collision pass: on the iiwa 14's cell 33
    of its 45 geoms, about a fifth of a physics step. With ``<compiler discardvisual="true">``
    MuJoCo's compiler drops them (and the materials and textures only they use) after it has
    computed the bodies' inertias, so a body whose mass comes from its geoms keeps it, and it
    keeps any geom a sensor names. The dynamics are the same to the bit
    (``tests/test_builder.py``: every moving body's mass and inertia, and a fall through
    contacts, for three robots on four surfaces); what changes are the masses of static bodies
    (the table, the markers: they move nothing, but the world's subtree mass and the viewer's
    force scaling ``stat.meanmass`` change with them). The model then renders as its collision
    geoms only.
    """
    spec.compiler.discardvisual = True


# --------------------------------------------------------------------------------------------------
# Helpers for the controller


def home_qpos(model: mujoco.MjModel) -> np.ndarray:
    """A copy of the ``home`` keyframe's qpos."""
    return np.array(model.key(HOME_KEY).qpos)


#: Static scene files (``python -m wiping.scene``): the defaults per KUKA arm, the sphere pad's.
STATIC_SCENES: dict[str, SceneParams] = {
    "scene.xml": SceneParams(robot="iiwa14"),
    "scene_lwr4.xml": SceneParams(robot="lwr4"),
    "scene_sphere.xml": SceneParams(robot="iiwa14", tool=ToolParams(pad="sphere")),
}


def static_scene_xml(params: SceneParams) -> str:
    """MJCF text of a scene (what ``models/scene*.xml`` contain)."""
    header = (
        "<!-- Generated by `python -m wiping.scene` from models/world.xml, the robot "
        f"file and models/tool.xml ({params.robot}, flat table, the {params.tool.pad} pad, the "
        "rest default SceneParams). Do not edit: change the sources and regenerate. -->\n"
    )
    return header + str(build_spec(params).to_xml())


def main(argv: list[str] | None = None) -> None:
    """Write the static scene files (``models/scene*.xml``) into ``--out-dir``, by default the
    checkout's ``models/``; an installed package is never written to (runs build in memory)."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--out-dir", type=Path, default=checkout_dir("models"))
    args = parser.parse_args(argv)
    if args.out_dir is None:
        parser.error(
            "--out-dir is required outside the checkout (an installed package is not written to)"
        )
    for filename, params in STATIC_SCENES.items():
        path = args.out_dir / filename
        path.write_text(static_scene_xml(params))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
