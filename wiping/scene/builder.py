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
   time step, the table body with its ``surface`` geom (box for flat/tilted, height field for
   sinusoidal, see :mod:`wiping.scene.surface`), optional mocap markers, and the ``home`` keyframe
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

from wiping._validation import check_nonnegative, check_positive, check_range, check_vector
from wiping.errors import ConfigError, ModelError
from wiping.scene.robots import MODELS_DIR, TOOL_LENGTH_M, get_robot
from wiping.scene.surface import SurfaceParams, hfield_spacing, surface_height

WORLD_XML: Path = MODELS_DIR / "world.xml"
TOOL_XML: Path = MODELS_DIR / "tool.xml"

TOOL_BODY = "tool"
SPONGE_BODY = "sponge"
SPONGE_JOINT = "sponge_joint"
PAD_GEOM = "pad"
PAD_VISUAL_GEOM = "pad_visual"
FT_SITE = "ft_site"
FT_FORCE_SENSOR = "ft_force"
FT_TORQUE_SENSOR = "ft_torque"
TOOL_TIP_SITE = "tool_tip"
TCP_SITE = "tcp"
TABLE_BODY = "table"
SURFACE_GEOM = "surface"
SURFACE_HFIELD = "surface_hfield"
MARKER_BODIES: tuple[str, str] = ("marker1", "marker2")
HOME_KEY = "home"

#: Half extents of the table top (x, y) and half thickness of the box top, m.
TABLE_HALF_X_M = 0.30
TABLE_HALF_Y_M = 0.35
TABLE_HALF_THICKNESS_M = 0.02
#: Height-field base thickness below its lowest point, m.
HFIELD_BASE_M = 0.02
#: The sphere-height-field collider reports one contact per grid prism touching the pad, and the
#: prisms sharing the nearest vertex report the same point: typically 6-10 coincident contacts.
#: N parallel soft contacts of impedance d act like one of d_eff = N d / (1 + (N - 1) d), which
#: for d = 0.1, N = 8 is 0.47 and brings back the popping that solimp dmin = 0.1 removes on the
#: box (measured: 96.9 % contact and 25 N spikes sliding at 0.38 m/s). The height-field geom
#: therefore takes over the pad's contact parameters (priority 2 > the pad's 1, same friction and
#: solref) with dmin divided by this number (then 100 % contact, no spikes).
HFIELD_DMIN_DIVISOR = 8.0
#: Where the markers start (out of the way), m.
MARKER_START: tuple[tuple[float, float, float], tuple[float, float, float]] = (
    (0.55, 0.45, 0.75),
    (0.55, -0.45, 0.75),
)
MARKER_RADIUS_M = 0.02


@dataclass(frozen=True)
class SceneParams:
    """Everything that defines one wiping scene.

    Attributes:
        robot: a registered robot (:func:`~wiping.scene.robots.robot_names`: ``"iiwa14"``,
            ``"lwr4"``, ``"panda"``, ...).
        surface: the table top (:class:`~wiping.scene.surface.SurfaceParams`).
        k_env_n_per_m: sponge (environment) stiffness k_env, N/m, > 0.
        sponge_damping_n_s_per_m: sponge damping c, N s/m, >= 0.
        friction_mu: sliding friction coefficient of the pad, >= 0.
        pad_radius_m: radius of the spherical pad, m, in [0.01, 0.04]; the pad's lowest point stays
            at the tool tip (flange to tip :data:`~wiping.scene.robots.TOOL_LENGTH_M`).
        contact_solimp: pad contact ``solimp`` (dmin, dmax, width, midpoint, power).
        contact_solref: pad contact ``solref`` (time constant s, damping ratio).
        timestep_s: physics time step, s, > 0.
        markers: add the mocap marker bodies ``marker1``, ``marker2`` (gesture coaching).
    """

    robot: str = "iiwa14"
    surface: SurfaceParams = field(default_factory=SurfaceParams)
    k_env_n_per_m: float = 3000.0
    sponge_damping_n_s_per_m: float = 30.0
    friction_mu: float = 0.3
    pad_radius_m: float = 0.025
    contact_solimp: tuple[float, float, float, float, float] = (0.1, 0.95, 0.002, 0.5, 2.0)
    contact_solref: tuple[float, float] = (0.004, 1.0)
    timestep_s: float = 0.001
    markers: bool = False

    def __post_init__(self) -> None:
        get_robot(self.robot)
        check_positive("k_env_n_per_m", self.k_env_n_per_m)
        check_nonnegative("sponge_damping_n_s_per_m", self.sponge_damping_n_s_per_m)
        check_nonnegative("friction_mu", self.friction_mu)
        check_range("pad_radius_m", self.pad_radius_m, 0.01, 0.04)
        imp = check_vector("contact_solimp", self.contact_solimp, 5)
        check_range("contact_solimp[0]", imp[0], 0.0, 1.0, lo_open=True, hi_open=True)
        check_range("contact_solimp[1]", imp[1], 0.0, 1.0, lo_open=True, hi_open=True)
        check_positive("contact_solimp[2]", imp[2])
        check_range("contact_solimp[3]", imp[3], 0.0, 1.0, lo_open=True, hi_open=True)
        check_range("contact_solimp[4]", imp[4], 1.0, math.inf)
        ref = check_vector("contact_solref", self.contact_solref, 2)
        check_positive("contact_solref[0]", ref[0])
        check_positive("contact_solref[1]", ref[1])
        check_positive("timestep_s", self.timestep_s)
        if not isinstance(self.surface, SurfaceParams):
            raise ConfigError(f"surface must be a SurfaceParams, got {type(self.surface).__name__}")
        if not isinstance(self.markers, bool):
            raise ConfigError(f"markers must be a bool, got {self.markers!r}")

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


def sponge_preload_m(sponge_mass_kg: float, k_env_n_per_m: float, g: float = 9.81) -> float:
    """Spring reference of ``sponge_joint``: ``q_ref = m g / k_env`` (m)."""
    return sponge_mass_kg * g / k_env_n_per_m


def _configure_tool(spec: mujoco.MjSpec, params: SceneParams) -> None:
    joint = spec.joint(SPONGE_JOINT)
    joint.stiffness = [params.k_env_n_per_m, 0.0, 0.0]  # linear term only (mujoco 4: polynomial)
    joint.damping = [params.sponge_damping_n_s_per_m, 0.0, 0.0]
    # Pre-load the spring by the sponge's weight: with the tool pointing down the sponge hangs at
    # q = 0 in free air, and in contact F_n = k_env q exactly (F_n - m g - k (q - q_ref) = 0).
    joint.springref = sponge_preload_m(float(spec.body(SPONGE_BODY).mass), params.k_env_n_per_m)
    tip = spec.site(TOOL_TIP_SITE)
    tip_z = float(tip.pos[2])
    r = params.pad_radius_m
    for name in (PAD_GEOM, PAD_VISUAL_GEOM):
        geom = spec.geom(name)
        geom.size = [r, 0.0, 0.0]
        geom.pos = [0.0, 0.0, tip_z - r]
    pad = spec.geom(PAD_GEOM)
    pad.friction = [params.friction_mu, 0.005, 0.0001]
    pad.solimp = list(params.contact_solimp)
    pad.solref = list(params.contact_solref)


def _add_table(spec: mujoco.MjSpec, params: SceneParams) -> None:
    """Table body ``table`` with the ``surface`` geom (formulas in :mod:`wiping.scene.surface`)."""
    surface = params.surface
    xw, yw, h = surface.work_point
    hx, hy, ht = TABLE_HALF_X_M, TABLE_HALF_Y_M, TABLE_HALF_THICKNESS_M
    table = spec.worldbody.add_body(name=TABLE_BODY, pos=[xw, yw, 0.0])
    material = spec.add_material(name="table_top", rgba=[0.82, 0.8, 0.76, 1.0])
    material.reflectance = 0.05
    spec.add_material(name="table_frame", rgba=[0.35, 0.3, 0.26, 1.0])
    common = {"contype": 1, "conaffinity": 3, "condim": 3}
    if surface.kind == "sinusoidal":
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
        solimp = list(params.contact_solimp)
        solimp[0] /= HFIELD_DMIN_DIVISOR
        table.add_geom(
            name=SURFACE_GEOM,
            type=mujoco.mjtGeom.mjGEOM_HFIELD,
            hfieldname=SURFACE_HFIELD,
            pos=[0.0, 0.0, zmin],
            material="table_top",
            priority=2,
            friction=[params.friction_mu, 0.005, 0.0001],
            solref=list(params.contact_solref),
            solimp=solimp,
            **common,
        )
        bottom = zmin - HFIELD_BASE_M
    else:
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
            **common,
        )
        bottom = h - hx * math.sin(theta) - 2.0 * ht * math.cos(theta)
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
    colours = ([0.9, 0.15, 0.15, 0.8], [0.15, 0.35, 0.9, 0.8])
    for name, pos, rgba in zip(MARKER_BODIES, MARKER_START, colours, strict=True):
        body = spec.worldbody.add_body(name=name, pos=list(pos), mocap=True)
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[MARKER_RADIUS_M, 0.0, 0.0],
            rgba=rgba,
            contype=0,
            conaffinity=0,
            group=2,
        )


def build_spec(params: SceneParams) -> mujoco.MjSpec:
    """The uncompiled :class:`mujoco.MjSpec` of the scene (see the module docstring)."""
    robot = get_robot(params.robot)
    spec = mujoco.MjSpec.from_string(_composed_xml(robot.mjcf(), robot.attachment_site))
    spec.option.timestep = params.timestep_s
    _configure_tool(spec, params)
    _add_table(spec, params)
    if params.markers:
        _add_markers(spec)
    key = spec.key(HOME_KEY)
    key.qpos = [*robot.home, 0.0]
    key.ctrl = [0.0] * robot.ndof
    return spec


def build_model(params: SceneParams) -> mujoco.MjModel:
    """Compile the scene described by ``params`` (keyframe ``home``: arm at ``RobotSpec.home``,
    sponge at 0)."""
    spec = build_spec(params)
    try:
        return spec.compile()
    except ValueError as exc:  # mujoco reports compile errors as ValueError
        raise ModelError(f"cannot compile the scene: {exc}") from exc


# --------------------------------------------------------------------------------------------------
# Helpers for the controller


def tool_mass(model: mujoco.MjModel) -> float:
    """Mass of the tool subtree (tool + sponge) below the F/T sensor, kg (weight compensation)."""
    return float(model.body_subtreemass[model.body(TOOL_BODY).id])


def tool_com_in_ft_frame(model: mujoco.MjModel) -> np.ndarray:
    """Centre of mass of the tool subtree in the ``ft_site`` frame (sponge at 0), m.

    With the subtree weight ``m g`` acting there, the sensor reads (site frame) the gravity wrench
    ``F = m R^T g``, ``τ = c × F`` on top of the contact wrench; subtract both to tare.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    site = data.site(FT_SITE)
    com_world = data.subtree_com[model.body(TOOL_BODY).id]
    return site.xmat.reshape(3, 3).T @ (com_world - site.xpos)


def home_qpos(model: mujoco.MjModel) -> np.ndarray:
    """A copy of the ``home`` keyframe's qpos."""
    return np.array(model.key(HOME_KEY).qpos)


def tool_length_m() -> float:
    """Flange to pad bottom at zero sponge compression, m."""
    return TOOL_LENGTH_M


#: Static scene files written by ``python -m wiping.scene``.
STATIC_SCENES: dict[str, SceneParams] = {
    "scene.xml": SceneParams(robot="iiwa14"),
    "scene_lwr4.xml": SceneParams(robot="lwr4"),
}


def static_scene_xml(params: SceneParams) -> str:
    """MJCF text of a scene (what ``models/scene*.xml`` contain)."""
    header = (
        "<!-- Generated by `python -m wiping.scene` from models/world.xml, the robot "
        "file and models/tool.xml (flat table, default SceneParams). Do not edit: change the "
        "sources and regenerate. -->\n"
    )
    return header + build_spec(params).to_xml()


def main(argv: list[str] | None = None) -> None:
    """Write the static scene files (``models/scene.xml``, ``models/scene_lwr4.xml``)."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--out-dir", type=Path, default=MODELS_DIR)
    args = parser.parse_args(argv)
    for filename, params in STATIC_SCENES.items():
        path = args.out_dir / filename
        path.write_text(static_scene_xml(params))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
