"""The robot registry, specs and robot models: kinematics against the published tables, limits,
geometry classes, inertia plausibility; the Panda from example-robot-data (extra ``robots``)."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import ClassVar

import mujoco
import numpy as np
import pytest

from wiping.errors import ConfigError, ModelError
from wiping.scene import panda, robots
from wiping.scene.inertia import check_body
from wiping.scene.robots import (
    KUKA_ACTUATOR_NAMES,
    KUKA_JOINT_NAMES,
    MODELS_DIR,
    TOOL_LENGTH_M,
    get_robot,
    register_robot,
    robot_names,
)

needs_panda = pytest.mark.skipif(
    not panda.available(), reason="example-robot-data (extra 'robots') is not installed"
)
KUKA = ("iiwa14", "lwr4")
ALL = [*KUKA, pytest.param("panda", marks=needs_panda)]

# ---------------------------------------------------------------------------------------------
# Independent forward kinematics from the published link tables (numpy only, no MuJoCo).

# iiwa 14: (pos in parent, quat wxyz unnormalised) of link1..link7, then the flange offset in link7.
IIWA_TABLE = [
    ((0.0, 0.0, 0.1575), (1, 0, 0, 0)),
    ((0.0, 0.0, 0.2025), (0, 0, 1, 1)),
    ((0.0, 0.2045, 0.0), (0, 0, 1, 1)),
    ((0.0, 0.0, 0.2155), (1, 1, 0, 0)),
    ((0.0, 0.1845, 0.0), (0, 0, 1, 1)),
    ((0.0, 0.0, 0.2155), (1, 1, 0, 0)),
    ((0.0, 0.081, 0.0), (0, 0, 1, 1)),
]
IIWA_FLANGE = (0.0, 0.0, 0.045)

# LWR 4+: standard DH (theta offset 0, d, a = 0, alpha) for joints 1..7; joint axes z, -y, z, +y, z,
# -y, z at q = 0 follow from the twist signs.
LWR_DH = [
    (0.3105, math.pi / 2),
    (0.0, -math.pi / 2),
    (0.40, -math.pi / 2),
    (0.0, math.pi / 2),
    (0.39, math.pi / 2),
    (0.0, -math.pi / 2),
    (0.078, 0.0),
]


def _quat_to_mat(q: tuple[float, ...]) -> np.ndarray:
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def iiwa_flange(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flange position and rotation from the body table: T = prod(T(pos, quat) Rz(q_i))."""
    p, r = np.zeros(3), np.eye(3)
    for (pos, quat), qi in zip(IIWA_TABLE, q, strict=True):
        p = p + r @ np.asarray(pos)
        r = r @ _quat_to_mat(quat) @ _rot(2, qi)
    return p + r @ np.asarray(IIWA_FLANGE), r


def lwr_flange(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flange pose from standard DH: T = prod(Rz(q_i) Tz(d_i) Rx(alpha_i))."""
    p, r = np.zeros(3), np.eye(3)
    for (d, alpha), qi in zip(LWR_DH, q, strict=True):
        r = r @ _rot(2, qi)
        p = p + r @ np.array([0.0, 0.0, d])
        r = r @ _rot(0, alpha)
    return p, r


# Panda: Franka's published modified (Craig) DH table, (a, d, alpha) per joint, then the flange.
PANDA_MDH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
]
PANDA_FLANGE_D = 0.107


def panda_flange(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flange pose from modified DH: T = prod(Rx(alpha_i) Tx(a_i) Rz(q_i) Tz(d_i)) Tz(d_F)."""
    p, r = np.zeros(3), np.eye(3)
    for (a, d, alpha), qi in zip(PANDA_MDH, q, strict=True):
        r = r @ _rot(0, alpha)
        p = p + r @ np.array([a, 0.0, 0.0])
        r = r @ _rot(2, qi)
        p = p + r @ np.array([0.0, 0.0, d])
    return p + r @ np.array([0.0, 0.0, PANDA_FLANGE_D]), r


EXPECTED_FK = {"iiwa14": iiwa_flange, "lwr4": lwr_flange, "panda": panda_flange}


def _load(name: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(get_robot(name).mjcf())


def _flange(model: mujoco.MjModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    data.qpos[: len(q)] = q
    mujoco.mj_kinematics(model, data)
    site = data.site("attachment_site")
    return site.xpos.copy(), site.xmat.reshape(3, 3).copy()


# ---------------------------------------------------------------------------------------------


def test_get_robot_names_and_error() -> None:
    assert robot_names() == ("iiwa14", "lwr4", "panda")
    assert get_robot("lwr4").name == "lwr4"
    with pytest.raises(ConfigError) as exc:
        get_robot("xyz")
    assert str(exc.value) == "robot must be one of 'iiwa14', 'lwr4', 'panda', got 'xyz'"


def test_register_robot(monkeypatch: pytest.MonkeyPatch) -> None:
    """A robot is a model plus a spec: a registered copy of the LWR builds under its new name."""
    monkeypatch.setattr(robots, "_ROBOTS", dict(robots._ROBOTS))
    spec = dataclasses.replace(get_robot("lwr4"), name="lwr4_copy")
    assert register_robot(spec) is spec
    assert robot_names()[-1] == "lwr4_copy"
    with pytest.raises(ConfigError) as exc:
        register_robot(spec)
    assert str(exc.value) == "robot 'lwr4_copy' is already registered"
    register_robot(spec, replace=True)
    with pytest.raises(ConfigError) as exc:
        register_robot("lwr4")  # type: ignore[arg-type]
    assert str(exc.value) == "spec must be a RobotSpec, got str"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"home": (0.0,) * 6}, "robot 'lwr4': home must have 7 entries (one per joint), got 6"),
        ({"home": (3.0,) * 7}, "robot 'lwr4': need q_min < q_max and home within them"),
        ({"qd_max": (0.0,) * 7}, "robot 'lwr4': qd_max and tau_max must be > 0"),
    ],
)
def test_robot_spec_validation(change: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        dataclasses.replace(get_robot("lwr4"), **change)  # type: ignore[arg-type]
    assert str(exc.value) == message


@pytest.mark.parametrize("name", ALL)
def test_fk_matches_tables(name: str) -> None:
    model = _load(name)
    spec = get_robot(name)
    rng = np.random.default_rng(7)
    qs = [np.array(spec.home)]
    qs += [rng.uniform(np.array(spec.q_min), np.array(spec.q_max)) for _ in range(3)]
    qs += [np.zeros(7)] if name in KUKA else []  # the Panda's joint 4 range excludes 0
    for q in qs:
        p, r = _flange(model, q)
        p_ref, r_ref = EXPECTED_FK[name](q)
        assert np.linalg.norm(p - p_ref) < 1e-3, (q, p, p_ref)
        assert np.allclose(r, r_ref, atol=1e-6)


def test_zero_pose_lengths() -> None:
    """q = 0: arm straight up; flange heights d1 + d3 + d5 + flange (iiwa) and DH sum (LWR)."""
    p, _ = _flange(_load("iiwa14"), np.zeros(7))
    assert np.allclose(p, [0.0, 0.0, 0.36 + 0.42 + 0.40 + 0.126], atol=1e-9)
    p, _ = _flange(_load("lwr4"), np.zeros(7))
    assert np.allclose(p, [0.0, 0.0, 0.3105 + 0.40 + 0.39 + 0.078], atol=1e-9)


@needs_panda
def test_panda_zero_pose() -> None:
    """q = 0 (outside joint 4's range, kinematics only): the offsets of links 4 and 5 cancel, the
    flange points down 0.088 m in front of the base axis."""
    p, r = _flange(_load("panda"), np.zeros(7))
    assert np.allclose(p, [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-9)
    assert np.allclose(r[:, 2], [0.0, 0.0, -1.0], atol=1e-9)


@pytest.mark.parametrize(
    ("name", "axes"),
    [
        ("iiwa14", ["z", "+y", "z", "-y", "z", "+y", "z"]),
        ("lwr4", ["z", "-y", "z", "+y", "z", "-y", "z"]),
        pytest.param("panda", ["z", "+y", "z", "-y", "z", "-y", "-z"], marks=needs_panda),
    ],
)
def test_joint_axes_at_zero(name: str, axes: list[str]) -> None:
    model = _load(name)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    vec = {"z": [0, 0, 1], "-z": [0, 0, -1], "+y": [0, 1, 0], "-y": [0, -1, 0]}
    for j, axis in enumerate(axes):
        assert np.allclose(data.xaxis[j], vec[axis], atol=1e-9)


@pytest.mark.parametrize("name", ALL)
def test_home_points_tool_down_over_work_point(name: str) -> None:
    """At home the flange z axis points down (< 1 deg), tool tip 3 cm over (0.55, 0, 0.35)."""
    p, r = _flange(_load(name), np.array(get_robot(name).home))
    angle = math.degrees(math.acos(np.clip(-r[2, 2], -1.0, 1.0)))
    assert angle < 1.0
    tip = p + TOOL_LENGTH_M * r[:, 2]
    assert np.allclose(tip, [0.55, 0.0, 0.38], atol=1e-3)


@pytest.mark.parametrize("name", ALL)
def test_model_matches_spec(name: str) -> None:
    model = _load(name)
    spec = get_robot(name)
    assert spec.ndof == 7
    assert model.nq == model.nv == model.nu == spec.ndof
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for i, (jname, aname) in enumerate(zip(spec.joint_names, spec.actuator_names, strict=True)):
        assert model.joint(i).name == jname
        assert model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
        assert model.jnt_dofadr[i] == i
        assert model.actuator(i).name == aname
        assert model.actuator_trnid[i, 0] == i
        assert model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
    # The flange site is on the last link: the body of the last joint.
    flange_body = model.site(spec.attachment_site).bodyid[0]
    assert flange_body == model.jnt_bodyid[spec.ndof - 1]
    # Radians (a degree-interpreted range would be ~50x smaller) and spec values.
    assert np.all(model.jnt_limited)
    assert np.allclose(model.jnt_range[:, 0], spec.q_min, atol=1e-5)
    assert np.allclose(model.jnt_range[:, 1], spec.q_max, atol=1e-5)
    assert np.all(np.diff(model.jnt_range, axis=1) > 2.0)
    assert np.all(model.actuator_ctrllimited)
    assert np.allclose(model.actuator_ctrlrange[:, 1], spec.tau_max)
    assert np.allclose(model.actuator_ctrlrange[:, 0], -np.array(spec.tau_max))
    assert np.allclose(model.actuator_gear[:, 0], 1.0)
    assert np.allclose(model.key("home").qpos, spec.home)
    assert len(spec.qd_max) == 7 and all(0.0 < v < 4.0 for v in spec.qd_max)


def test_kuka_bodies() -> None:
    for name in KUKA:
        model = _load(name)
        assert [model.joint(i).name for i in range(7)] == list(KUKA_JOINT_NAMES)
        assert [model.actuator(i).name for i in range(7)] == list(KUKA_ACTUATOR_NAMES)
        for b in ("base", *(f"link{i}" for i in range(1, 8))):
            model.body(b)
        assert model.site("attachment_site").bodyid[0] == model.body("link7").id


def test_masses() -> None:
    iiwa = _load("iiwa14")
    assert np.allclose(iiwa.body_mass[1:], [5.0, 5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2])
    assert np.allclose(iiwa.body_inertia[iiwa.body("link2").id], [0.0305, 0.0304, 0.011], atol=1e-4)
    lwr = _load("lwr4")
    assert np.allclose(lwr.body_mass[1:], [2.0, 2.35, 2.35, 2.35, 2.35, 2.35, 1.1, 0.25])


@pytest.mark.parametrize("name", ALL)
def test_geom_classes(name: str) -> None:
    """Visual geoms: group 2, no contacts. Collision geoms: group 3, never collide mutually."""
    model = _load(name)
    groups = set(model.geom_group.tolist())
    assert groups == {2, 3}
    for g in range(model.ngeom):
        if model.geom_group[g] == 2:
            assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
        else:
            assert model.geom_contype[g] != 0
            assert model.geom_conaffinity[g] == 0


@pytest.mark.parametrize("filename", ["iiwa14.xml", "lwr4.xml", "tool.xml", "world.xml"])
def test_model_file_loads_alone(filename: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(MODELS_DIR / filename))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    text = (MODELS_DIR / filename).read_text()
    assert '<compiler angle="radian" autolimits="true"/>' in text
    assert '<option integrator="implicitfast"' in text


def _tip_ik(model: mujoco.MjModel, q0: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Joint angles putting the tool tip (flange + TOOL_LENGTH_M along its z) at ``target`` with
    the tool axis straight down: damped least squares from ``q0`` (minimum-norm steps)."""
    data = mujoco.MjData(model)
    site = model.site("attachment_site").id
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    q = q0.copy()
    for _ in range(50):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        rot = data.site_xmat[site].reshape(3, 3)
        tip = data.site_xpos[site] + TOOL_LENGTH_M * rot[:, 2]
        err = np.r_[target - tip, np.cross(rot[:, 2], [0.0, 0.0, -1.0])]
        mujoco.mj_jacSite(model, data, jp, jr, site)
        jac = np.vstack([jp + TOOL_LENGTH_M * np.cross(rot[:, 2], jr.T).T, jr])
        q += jac.T @ np.linalg.solve(jac @ jac.T + 1e-9 * np.eye(6), err)
    return q


@pytest.mark.parametrize("name", ALL)
def test_stroke_stays_away_from_limits_and_singularities(name: str) -> None:
    """Tool down 3 cm over the table along x in [0.40, 0.70] m: every joint at least 10 deg from
    its limits (measured minima: iiwa 12.6, LWR 16.1, Panda 40.4 deg, all at x = 0.40), and the
    tool-tip Jacobian's smallest singular value above 0.09 (m or rad per rad; a stretched arm or
    aligned wrist axes would take it to 0; minima at x = 0.70: 0.133, 0.098, 0.101)."""
    model = _load(name)
    spec = get_robot(name)
    data = mujoco.MjData(model)
    lo, hi = np.array(spec.q_min), np.array(spec.q_max)
    q = np.array(spec.home)
    for x in np.linspace(0.40, 0.70, 13):
        q = _tip_ik(model, q, np.array([x, 0.0, 0.38]))
        margin = np.degrees(np.minimum(q - lo, hi - q))
        assert margin.min() > 10.0, (x, margin)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        jp, jr = np.zeros((3, 7)), np.zeros((3, 7))
        mujoco.mj_jacSite(model, data, jp, jr, model.site("attachment_site").id)
        axis = data.site("attachment_site").xmat.reshape(3, 3)[:, 2]
        jac = np.vstack([jp + TOOL_LENGTH_M * np.cross(axis, jr.T).T, jr])
        assert np.linalg.svd(jac, compute_uv=False).min() > 0.09, x


@pytest.mark.parametrize("name", ALL)
def test_inertias_are_plausible(name: str) -> None:
    """Every body of every arm passes the bound and triangle checks of wiping.scene.inertia."""
    model = _load(name)
    for b in range(1, model.nbody):
        check = check_body(model, b)
        assert check.plausible, check


# ---------------------------------------------------------------------------------------------
# The Panda


def _raw_panda() -> mujoco.MjModel:
    """The URDF as MuJoCo compiles it (after the text edits and the geometry classes)."""
    urdf, _, _ = panda.prepared_urdf(panda.share_dir())
    spec = mujoco.MjSpec.from_string(urdf)
    panda._add_geometry(spec)
    return spec.compile()


@needs_panda
def test_panda_urdf_agrees_with_the_public_limits() -> None:
    root = ET.parse(panda.share_dir() / panda.URDF_RELATIVE).getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    for i, name in enumerate(panda.JOINT_NAMES):
        limit = joints[name].find("limit")
        assert limit is not None
        assert float(limit.get("lower", "nan")) == pytest.approx(panda.Q_MIN[i])
        assert float(limit.get("upper", "nan")) == pytest.approx(panda.Q_MAX[i])
        assert float(limit.get("effort", "nan")) == pytest.approx(panda.TAU_MAX[i])
        assert float(limit.get("velocity", "nan")) == pytest.approx(panda.QD_MAX[i])


@needs_panda
def test_panda_drives() -> None:
    model = _load("panda")
    assert np.allclose(model.dof_armature, panda.ARMATURE)
    assert np.allclose(model.dof_damping, panda.DAMPING)
    assert np.all(model.dof_frictionloss == 0.0)
    assert np.all(model.jnt_actfrclimited)
    assert np.allclose(model.jnt_actfrcrange[:, 1], panda.TAU_MAX)
    assert np.allclose(model.jnt_actfrcrange[:, 0], -np.array(panda.TAU_MAX))


@needs_panda
def test_panda_urdf_preparation() -> None:
    """Visuals dropped explicitly, hand and fingers removed, package:// resolved; one collision
    and one visual copy of each link's STL mesh; the flange site at panda_joint8's origin."""
    share = panda.share_dir()
    urdf, pos, quat = panda.prepared_urdf(share)
    root = ET.fromstring(urdf)
    assert not list(root.iter("visual"))
    assert "package://" not in urdf and ".dae" not in urdf
    assert {link.get("name") for link in root.findall("link")} == set(panda.LINK_NAMES)
    assert len(root.findall("joint")) == 7
    for mesh in root.iter("mesh"):
        path = Path(mesh.get("filename", ""))
        assert path.is_absolute() and path.is_file() and path.suffix == ".stl"
    assert np.allclose(pos, [0.0, 0.0, 0.107]) and np.allclose(quat, [1.0, 0.0, 0.0, 0.0])
    model = _load("panda")
    assert model.nbody == 9 and model.nmesh == 8
    assert [model.body(i).name for i in range(1, 9)] == list(panda.LINK_NAMES)
    for link in panda.LINK_NAMES:
        col, vis = model.geom(f"{link}_collision"), model.geom(f"{link}_visual")
        assert col.bodyid[0] == vis.bodyid[0] == model.body(link).id
        assert col.dataid[0] == vis.dataid[0]
        assert (col.group[0], col.contype[0], col.conaffinity[0]) == (3, 2, 0)
        assert (vis.group[0], vis.contype[0], vis.conaffinity[0]) == (2, 0, 0)
    assert model.ngeom == 16
    site = model.site("attachment_site")
    assert site.bodyid[0] == model.body("panda_link7").id
    assert np.allclose(site.pos, [0.0, 0.0, 0.107]) and np.allclose(site.quat, [1, 0, 0, 0])


@needs_panda
def test_panda_inertia_corrections() -> None:
    """Exactly links 1, 2 and 7 fail the plausibility check as shipped; they are replaced by
    the uniform solid of their collision mesh; masses and centres of mass are kept."""
    raw, model = _raw_panda(), _load("panda")
    failing = {n for n in panda.LINK_NAMES if not check_body(raw, raw.body(n).id).plausible}
    assert failing == {"panda_link1", "panda_link2", "panda_link7"}
    corrections = panda.inertia_corrections()
    assert set(corrections) == failing
    assert check_body(raw, raw.body("panda_link1").id).worst_ratio == pytest.approx(5.88, abs=0.01)
    for name, (before, after) in corrections.items():
        assert np.allclose(before, raw.body(name).inertia)
        assert np.allclose(np.sort(after), np.sort(model.body(name).inertia))
    for name in panda.LINK_NAMES:
        # (the MJCF text keeps 6 significant digits)
        assert model.body(name).mass[0] == pytest.approx(raw.body(name).mass[0], rel=1e-5)
        assert np.allclose(model.body(name).ipos, raw.body(name).ipos, rtol=1e-5, atol=1e-9)
        if name not in failing:
            assert np.allclose(model.body(name).inertia, raw.body(name).inertia, rtol=1e-5)
    # The moving links' total mass (URDF).
    assert sum(model.body(n).mass[0] for n in panda.LINK_NAMES[1:]) == pytest.approx(
        16.06, abs=0.01
    )


def test_panda_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    def missing(name: str) -> importlib.metadata.Distribution:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(ModelError) as exc:
        get_robot("panda").mjcf()
    assert str(exc.value) == (
        "robot 'panda' needs the optional extra 'robots': pip install -e '.[robots]'"
    )


def test_panda_package_without_urdf(monkeypatch: pytest.MonkeyPatch) -> None:
    class Empty:
        files: ClassVar[list[object]] = []

    monkeypatch.setattr(importlib.metadata, "distribution", lambda name: Empty())
    with pytest.raises(ModelError) as exc:
        panda.share_dir()
    assert str(exc.value) == (
        "example-robot-data is installed without robots/panda_description/urdf/panda.urdf; "
        "reinstall it: pip install -e '.[robots]'"
    )


def test_urdf_rpy_quaternion() -> None:
    """URDF rpy is R = Rz(yaw) Ry(pitch) Rx(roll)."""
    rng = np.random.default_rng(11)
    for roll, pitch, yaw in rng.uniform(-math.pi, math.pi, size=(5, 3)):
        quat = panda._rpy_quat((roll, pitch, yaw))
        assert np.allclose(_quat_to_mat(tuple(quat)), _rot(2, yaw) @ _rot(1, pitch) @ _rot(0, roll))
