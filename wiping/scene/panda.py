"""The Franka Emika Panda, compiled from the URDF of the optional package ``example-robot-data``.

Source: ``<share>/robots/panda_description/urdf/panda.urdf`` of ``example-robot-data`` (extra
``robots``: ``pip install -e '.[robots]'``), where ``<share>`` is the package's installed
``share/example-robot-data`` folder, found through the package's installed-file list
(:func:`share_dir`; no site-packages path is assumed). Without the package, :func:`mjcf` raises
:class:`~wiping.errors.ModelError` ``robot 'panda' needs the optional extra 'robots': pip install -e
'.[robots]'``.

What :func:`build_spec` does to the URDF, in order:

1. **Text** (ElementTree, before MuJoCo sees it): every ``<visual>`` is removed (they are COLLADA
   ``.dae`` meshes, which MuJoCo cannot read; its URDF importer would drop them silently), the hand,
   the fingers, ``panda_hand_tcp`` and the massless flange link ``panda_link8`` are removed with
   their joints (the wiping tool replaces the hand), and every ``package://example-robot-data/``
   mesh URI is replaced by the installed share folder (MuJoCo cannot resolve ``package://``). The
   compiler keeps static bodies (``fusestatic="false"``: ``panda_link0`` stays the base body) and
   the paths as given.
2. **Geometry**: the URDF's STL collision meshes become collision geoms (group 3, contype 2,
   conaffinity 0: they touch the table only), and each is repeated as a visual geom (group 2, no
   contacts, white/grey materials), as in the KUKA models.
3. **Flange**: the site ``attachment_site`` sits on ``panda_link7`` at the pose of the removed fixed
   joint ``panda_joint8`` (0.107 m along link 7's z axis, no rotation): the tool's ``tool`` body is
   placed there, its axis pointing out of the flange.
4. **Joints and drives**: ranges, velocity and torque limits are the public Franka numbers (the
   Franka Control Interface's "robot and interface specifications"; the URDF carries the same
   ranges and efforts, which the tests check). The URDF has no actuators, 0.003 N m s/rad of
   damping and no armature; added here:

   * gear-1 ``motor`` actuators ``panda_actuator1..7`` with ``ctrlrange = ±tau_max``
     (87 N m for joints 1–4, 12 N m for joints 5–7);
   * armature (reflected rotor inertia) 0.1 kg m² and viscous damping 1 N m s/rad on every joint:
     the values of the MuJoCo Menagerie Panda model (derived from the same Franka URDF), a widely
     used public choice; neither is identified (Franka publishes neither). A rotor of order
     1e-5 kg m² behind a gear of order 100:1 reflects about 0.1 kg m², the armature the KUKA
     models use too. At the stroke's joint speeds (at most 1.5 rad/s on the elbow, 0.5 rad/s on
     the wrist) the damping costs at most 1.5 N m of the 87 N m and 0.5 N m of the 12 N m drives,
     and the impedance's feed-forward ``B q̇_ref`` compensates it along the reference. (First
     tried: 0.1/0.05 kg m² and 0.3/0.1 N m s/rad for the 87/12 N m drives, which gave the same
     Fig. 4 numbers within the noise but H(diff) 0.003 N above H(direct); see docs/scenarios.md.
     The loop also runs without any armature: checked for 5 periods.)

5. **Inertias** (:mod:`wiping.scene.inertia`): every link is checked against its collision mesh.
   Three links carry moments that no body of that mass inside that mesh can have (principal
   moment over its bound ``m max r_⊥²`` across the mesh vertices; URDF values):

   ========= ======== ========================= ============ =========================
   link      mass kg  URDF moments kg m²        worst ratio  corrected moments kg m²
   ========= ======== ========================= ============ =========================
   link1     4.971    0.7071, 0.7034, 0.0085    5.9          0.0294, 0.0276, 0.0098
   link2     0.647    0.0310, 0.0283, 0.0027    3.3          0.0039, 0.0036, 0.0013
   link7     0.736    0.0127, 0.0101, 0.0045    2.4          0.0011, 0.0009, 0.0005
   ========= ======== ========================= ============ =========================

   Link 1's 0.707 kg m² is a radius of gyration of 0.38 m, 1.5 times the height of the whole link
   (its collision mesh is 0.11 × 0.19 × 0.25 m). Its two large moments are about axes
   perpendicular to joint 1, the only axis link 1 ever turns about, so they never enter the
   dynamics and no torque measurement can determine them: they look like torque-equivalent
   identified parameters rather than a rigid body. Those three links get the inertia of a
   uniform-density solid of their collision mesh with the URDF mass, about the solid's centroid
   and along its principal axes, placed at the URDF centre of mass (masses and centres of mass are
   kept: they are plausible and they set the gravity torques). About the joint axes this changes
   link 1 from 0.0091 to 0.0119 kg m², link 2 from 0.026 to 0.0034 and link 7 from 0.0048 to
   0.0011 kg m². The other links pass (worst ratio 0.64 for link3, 0.54 for link5, 0.49 for
   link0, at most 0.32 for link4 and link6) and are kept, although link5's moments are about 3.5
   times those of its uniform solid. :func:`inertia_corrections` returns what was changed.

6. **Keyframe** ``home``: the tool straight down over the work point (x = 0.55 m, y = 0), tip 3 cm
   above the default table top (z = 0.35 m), joints 1, 3, 5, 7 at 0, found by solving the planar
   position/orientation equations for joints 2, 4 and 6. The base stays at the world origin on
   the pedestal, like the KUKA arms: over the stroke x in [0.40, 0.70] m (tool down, same height)
   the elbow (joint 4) runs from −136° to −68° (limits −176° and −4°; the arm is stretched, the
   shoulder-to-wrist distance largest, at about −27°), joint 2 from −29° to +28° (limit ±101°) and
   the wrist (joint 6) from 96° to 108° (limits −1° and 215°; wrist singularity at 0°).
"""

from __future__ import annotations

import functools
import importlib.metadata
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco

from wiping.errors import ModelError
from wiping.scene.inertia import check_body, mesh_geom_triangles, principal, solid_mesh_inertia

NAME = "panda"
#: The distribution that ships the URDF, and the extra that installs it.
PACKAGE = "example-robot-data"
EXTRA = "robots"
MISSING_MESSAGE = f"robot {NAME!r} needs the optional extra {EXTRA!r}: pip install -e '.[{EXTRA}]'"
#: The URDF, relative to the package's share folder.
URDF_RELATIVE = "robots/panda_description/urdf/panda.urdf"
_SHARE_SUFFIX = "share/example-robot-data"
_PACKAGE_URI = "package://example-robot-data/"

#: Links removed from the URDF (hand, fingers, their frames, the massless flange link).
REMOVED_LINKS: tuple[str, ...] = (
    "panda_link8",
    "panda_hand",
    "panda_hand_tcp",
    "panda_leftfinger",
    "panda_rightfinger",
)
#: The fixed joint whose origin is the flange; the body the flange site goes on.
FLANGE_JOINT = "panda_joint8"
FLANGE_BODY = "panda_link7"
FLANGE_SITE = "attachment_site"
HOME_KEY = "home"

LINK_NAMES: tuple[str, ...] = tuple(f"panda_link{i}" for i in range(8))
JOINT_NAMES: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"panda_actuator{i}" for i in range(1, 8))

# Public Franka Emika Panda limits (rad, rad/s, N m).
Q_MIN: tuple[float, ...] = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
Q_MAX: tuple[float, ...] = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
QD_MAX: tuple[float, ...] = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
TAU_MAX: tuple[float, ...] = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: Added drive parameters (module docstring, step 4): kg m² and N m s/rad.
ARMATURE: tuple[float, ...] = (0.1,) * 7
DAMPING: tuple[float, ...] = (1.0,) * 7
#: Tool down over (0.55, 0, 0.38) with the 0.13 m tool (module docstring, step 6).
HOME: tuple[float, ...] = (0.0, -0.0369, 0.0, -1.9081, 0.0, 1.8712, 0.0)

Moments = tuple[float, float, float]
#: ``{link: (URDF principal moments, corrected principal moments)}``, kg m².
Corrections = dict[str, tuple[Moments, Moments]]

_VISUAL_RGBA = {"panda_white": (0.95, 0.95, 0.95, 1.0), "panda_grey": (0.25, 0.25, 0.27, 1.0)}
_COLLISION_RGBA = (0.5, 0.5, 0.9, 0.4)


def share_dir() -> Path:
    """The installed ``share/example-robot-data`` folder of the package ``example-robot-data``.

    Found from the distribution's list of installed files (``importlib.metadata``), so it works
    wherever the package is installed (virtualenv, user site, system).

    Raises:
        ModelError: :data:`MISSING_MESSAGE` when the package is not installed, or a one-line
            message when it is installed without the Panda's URDF.
    """
    try:
        dist = importlib.metadata.distribution(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        raise ModelError(MISSING_MESSAGE) from None
    suffix = f"{_SHARE_SUFFIX}/{URDF_RELATIVE}"
    for entry in dist.files or ():
        if entry.as_posix().endswith(suffix):
            urdf = Path(str(dist.locate_file(entry)))
            if urdf.is_file():
                return urdf.parents[len(Path(URDF_RELATIVE).parts) - 1]
    raise ModelError(
        f"{PACKAGE} is installed without {URDF_RELATIVE}; reinstall it: pip install -e '.[{EXTRA}]'"
    )


def available() -> bool:
    """Whether the optional package with the Panda's URDF is installed."""
    try:
        share_dir()
    except ModelError:
        return False
    return True


def _rpy_quat(rpy: tuple[float, float, float]) -> list[float]:
    """Quaternion (w, x, y, z) of URDF roll-pitch-yaw (fixed axes x, then y, then z)."""
    (cr, sr), (cp, sp), (cy, sy) = ((math.cos(a / 2.0), math.sin(a / 2.0)) for a in rpy)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


def _floats(text: str | None, n: int) -> tuple[float, ...]:
    values = tuple(float(v) for v in (text or " ".join(["0"] * n)).split())
    if len(values) != n:
        raise ModelError(f"expected {n} numbers in the URDF, got {text!r}")
    return values


def prepared_urdf(share: Path) -> tuple[str, list[float], list[float]]:
    """Step 1 of the module docstring: the edited URDF text, and the flange pose (position, wxyz
    quaternion in ``panda_link7``) read from the removed ``panda_joint8``."""
    path = share / URDF_RELATIVE
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"cannot read {path}: {exc}") from exc
    removed = set(REMOVED_LINKS)
    flange: tuple[list[float], list[float]] | None = None
    for link in list(root.findall("link")):
        if link.get("name") in removed:
            root.remove(link)
            continue
        for visual in link.findall("visual"):
            link.remove(visual)
    for joint in list(root.findall("joint")):
        parent, child = joint.find("parent"), joint.find("child")
        names = {e.get("link") for e in (parent, child) if e is not None}
        if not names & removed:
            continue
        if joint.get("name") == FLANGE_JOINT:
            if parent is None or parent.get("link") != FLANGE_BODY:
                raise ModelError(f"{FLANGE_JOINT} must be a child of {FLANGE_BODY} in {path}")
            origin = joint.find("origin")
            xyz = _floats(None if origin is None else origin.get("xyz"), 3)
            rpy = _floats(None if origin is None else origin.get("rpy"), 3)
            flange = (list(xyz), _rpy_quat((rpy[0], rpy[1], rpy[2])))
        root.remove(joint)
    if flange is None:
        raise ModelError(f"{path} has no joint {FLANGE_JOINT!r} (the flange)")
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename", "")
        if not uri.startswith(_PACKAGE_URI):
            raise ModelError(f"unexpected mesh URI {uri!r} in {path}")
        mesh_path = share / uri[len(_PACKAGE_URI) :]
        if not mesh_path.is_file():
            raise ModelError(f"mesh file not found: {mesh_path}")
        mesh.set("filename", str(mesh_path))
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(
        extension,
        "compiler",
        {"angle": "radian", "fusestatic": "false", "strippath": "false", "discardvisual": "false"},
    )
    return ET.tostring(root, encoding="unicode"), flange[0], flange[1]


def _compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as exc:
        raise ModelError(f"cannot compile the Panda model: {exc}") from exc


def _add_geometry(spec: mujoco.MjSpec) -> None:
    """Step 2: collision class on the URDF's meshes, a visual copy of each."""
    for name, rgba in _VISUAL_RGBA.items():
        spec.add_material(name=name, rgba=list(rgba))
    for body_name in LINK_NAMES:
        body = spec.body(body_name)
        if body is None:
            raise ModelError(f"the Panda URDF has no link {body_name!r}")
        meshes = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH]
        if len(meshes) != 1:
            raise ModelError(f"{body_name} must have one collision mesh, got {len(meshes)}")
        geom = meshes[0]
        geom.name = f"{body_name}_collision"
        geom.group, geom.contype, geom.conaffinity = 3, 2, 0
        geom.density = 0.0
        geom.rgba = list(_COLLISION_RGBA)
        body.add_geom(
            name=f"{body_name}_visual",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=geom.meshname,
            pos=list(geom.pos),
            quat=list(geom.quat),
            group=2,
            contype=0,
            conaffinity=0,
            density=0.0,
            material="panda_grey" if body_name in ("panda_link0", "panda_link7") else "panda_white",
        )


def _configure_joints(spec: mujoco.MjSpec) -> None:
    """Step 4: ranges, armature, damping, motors."""
    for i, name in enumerate(JOINT_NAMES):
        joint = spec.joint(name)
        if joint is None or joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelError(f"the Panda URDF has no revolute joint {name!r}")
        joint.range = [Q_MIN[i], Q_MAX[i]]
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.armature = ARMATURE[i]
        joint.damping = [DAMPING[i], 0.0, 0.0]
        joint.frictionloss = 0.0
        spec.add_actuator(
            name=ACTUATOR_NAMES[i],
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ctrlrange=[-TAU_MAX[i], TAU_MAX[i]],
        )


def _correct_inertias(spec: mujoco.MjSpec) -> Corrections:
    """Step 5: replace implausible link inertias; returns ``{link: (before, after)}``."""
    model = _compile(spec)
    corrected: Corrections = {}
    for name in LINK_NAMES:
        bid = model.body(name).id
        check = check_body(model, bid)
        if check.plausible:
            continue
        geom = model.geom(f"{name}_collision").id
        tensor = solid_mesh_inertia(mesh_geom_triangles(model, geom), check.mass)
        moments, quat = principal(tensor)
        body = spec.body(name)
        body.explicitinertial = True
        body.inertia = moments.tolist()
        body.iquat = quat.tolist()
        body.fullinertia = [math.nan] * 6
        after = (float(moments[0]), float(moments[1]), float(moments[2]))
        corrected[name] = (check.moments, after)
    return corrected


def build_spec(share: Path) -> tuple[mujoco.MjSpec, Corrections]:
    """The Panda's :class:`mujoco.MjSpec` (module docstring) and the inertia corrections made."""
    urdf, flange_pos, flange_quat = prepared_urdf(share)
    try:
        spec = mujoco.MjSpec.from_string(urdf)
    except ValueError as exc:
        raise ModelError(f"cannot load the Panda URDF: {exc}") from exc
    spec.modelname = NAME
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    _add_geometry(spec)
    _configure_joints(spec)
    spec.body(FLANGE_BODY).add_site(name=FLANGE_SITE, pos=flange_pos, quat=flange_quat)
    spec.add_key(name=HOME_KEY, qpos=list(HOME), ctrl=[0.0] * len(HOME))
    corrected = _correct_inertias(spec)
    _compile(spec)
    return spec, corrected


@functools.cache
def _cached(share: Path) -> tuple[str, Corrections]:
    spec, corrected = build_spec(share)
    return spec.to_xml(), dict(corrected)


def mjcf() -> str:
    """MJCF text of the Panda arm (meshes by absolute path into the installed package).

    Raises:
        ModelError: the optional package is missing (:data:`MISSING_MESSAGE`).
    """
    return _cached(share_dir())[0]


def inertia_corrections() -> Corrections:
    """``{link: (URDF principal moments, corrected principal moments)}`` of the replaced links."""
    return dict(_cached(share_dir())[1])


__all__ = [
    "ACTUATOR_NAMES",
    "ARMATURE",
    "DAMPING",
    "HOME",
    "JOINT_NAMES",
    "MISSING_MESSAGE",
    "QD_MAX",
    "Q_MAX",
    "Q_MIN",
    "TAU_MAX",
    "available",
    "build_spec",
    "inertia_corrections",
    "mjcf",
    "prepared_urdf",
    "share_dir",
]
