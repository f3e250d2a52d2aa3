"""The scene builder: names, parameters, keyframe, contacts, static scene files, static pressing.

The scenes here carry the 25 mm sphere (:data:`SPHERE`), whose one contact point the cell's
contract and these presses were written on; the flat pad's scenes (the default) are tested in
``tests/test_face.py`` and ``tests/test_patch.py``."""

from __future__ import annotations

import importlib.metadata
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from wiping.errors import ConfigError, ModelError
from wiping.scene import panda
from wiping.scene.builder import (
    FT_FORCE_SENSOR,
    FT_SITE,
    FT_TORQUE_SENSOR,
    HAND_BODY,
    HFIELD_DMIN_DIVISOR,
    HOME_KEY,
    MARKER_BODIES,
    STATIC_SCENES,
    SURFACE_GEOM,
    TABLE_BODY,
    TCP_SITE,
    TOOL_BODY,
    SceneParams,
    build_model,
    home_qpos,
    main,
    strip_visual,
)
from wiping.scene.payload import tool_mass
from wiping.scene.robots import MODELS_DIR, TOOL_LENGTH_M, get_robot
from wiping.scene.surface import SurfaceParams, closest_point, surface_height, surface_normal
from wiping.scene.tool import (
    PAD_GEOM,
    SPONGE_BODY,
    SPONGE_JOINT,
    TOOL_TIP_SITE,
    ToolParams,
)

G = 9.81
needs_panda = pytest.mark.skipif(
    not panda.available(), reason="example-robot-data (extra 'robots') is not installed"
)
ROBOTS = ["iiwa14", "lwr4", pytest.param("panda", marks=needs_panda)]
SPHERE = ToolParams(pad="sphere")


def _scene(**kwargs: object) -> SceneParams:
    """``SceneParams(**kwargs)`` with the sphere pad unless ``tool`` is given."""
    kwargs.setdefault("tool", SPHERE)
    return SceneParams(**kwargs)  # type: ignore[arg-type]


def _home_data(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return data


def _ik_down(model: mujoco.MjModel, target: np.ndarray) -> np.ndarray:
    """Arm q putting the rigid tcp site at ``target`` with the tool axis down (damped LSQ)."""
    data = mujoco.MjData(model)
    q = home_qpos(model)
    site = model.site(TCP_SITE).id
    jp = np.zeros((3, model.nv))
    jr = np.zeros((3, model.nv))
    for _ in range(60):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        rot = data.site_xmat[site].reshape(3, 3)
        err = np.r_[target - data.site_xpos[site], np.cross(rot[:, 2], [0.0, 0.0, -1.0])]
        mujoco.mj_jacSite(model, data, jp, jr, site)
        jac = np.vstack([jp, jr])[:, :7]
        q[:7] += jac.T @ np.linalg.solve(jac @ jac.T + 1e-9 * np.eye(6), err)
    return q


def _press(model: mujoco.MjModel, target: np.ndarray, steps: int = 2500) -> mujoco.MjData:
    """Hold the arm with a joint PD (+ bias forces) at the IK posture for ``target``."""
    q_ref = _ik_down(model, target)[:7]
    data = _home_data(model)
    for _ in range(steps):
        data.ctrl[:] = 3000.0 * (q_ref - data.qpos[:7]) - 100.0 * data.qvel[:7] + data.qfrc_bias[:7]
        mujoco.mj_step(model, data)
    return data


def _pad_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> list[tuple[int, np.ndarray]]:
    pad = model.geom(PAD_GEOM).id
    out = []
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if pad in (con.geom1, con.geom2):
            mujoco.mj_contactForce(model, data, i, f6)
            out.append((i, f6.copy()))
    return out


# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("robot", ROBOTS)
def test_names_and_structure(robot: str) -> None:
    """The contract elements, the same for every robot: arm dofs first with actuator i a gear-1
    motor on dof i, the sponge's slide joint after them, the tool on the flange body."""
    spec = get_robot(robot)
    n = spec.ndof
    model = build_model(_scene(robot=robot))
    for body in (TOOL_BODY, SPONGE_BODY, TABLE_BODY):
        model.body(body)
    flange = model.site(spec.attachment_site).bodyid[0]
    assert flange == model.jnt_bodyid[n - 1]  # the last arm link
    assert model.body(TOOL_BODY).parentid[0] == flange
    assert model.body(SPONGE_BODY).parentid[0] == model.body(TOOL_BODY).id
    for site in (FT_SITE, TOOL_TIP_SITE, TCP_SITE):
        model.site(site)
    assert model.site(FT_SITE).bodyid[0] == model.body(TOOL_BODY).id
    assert model.site(TOOL_TIP_SITE).bodyid[0] == model.body(SPONGE_BODY).id
    assert model.nq == n + 1 and model.nv == n + 1 and model.nu == n
    assert [model.joint(i).name for i in range(n)] == list(spec.joint_names)
    assert np.array_equal(model.jnt_dofadr[:n], np.arange(n))
    assert np.array_equal(model.actuator_trnid[:, 0], np.arange(n))
    assert np.all(model.actuator_gear[:, 0] == 1.0)
    assert np.allclose(model.actuator_ctrlrange[:, 1], spec.tau_max)
    assert model.joint(SPONGE_JOINT).id == n and model.jnt_dofadr[n] == n
    assert model.joint(SPONGE_JOINT).type[0] == mujoco.mjtJoint.mjJNT_SLIDE
    assert model.geom(PAD_GEOM).bodyid[0] == model.body(SPONGE_BODY).id
    assert model.geom(SURFACE_GEOM).bodyid[0] == model.body(TABLE_BODY).id
    assert model.sensor(FT_FORCE_SENSOR).type[0] == mujoco.mjtSensor.mjSENS_FORCE
    assert model.sensor(FT_TORQUE_SENSOR).type[0] == mujoco.mjtSensor.mjSENS_TORQUE
    assert model.sensor(FT_FORCE_SENSOR).objid[0] == model.site(FT_SITE).id
    assert [model.actuator(i).name for i in range(n)] == list(spec.actuator_names)
    assert tool_mass(model) == pytest.approx(0.45)
    assert model.key(HOME_KEY).id == 0 and model.nkey == 1
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


@pytest.mark.parametrize("robot", ROBOTS)
def test_home_keyframe(robot: str) -> None:
    model = build_model(_scene(robot=robot))
    assert np.allclose(home_qpos(model), [*get_robot(robot).home, 0.0])
    data = _home_data(model)
    tip = data.site(TOOL_TIP_SITE)
    axis = tip.xmat.reshape(3, 3)[:, 2]
    assert math.degrees(math.acos(-axis[2])) < 1.0
    assert np.allclose(tip.xpos, [0.55, 0.0, 0.38], atol=1e-3)
    assert np.allclose(data.site(TCP_SITE).xpos, tip.xpos)
    flange = data.site(get_robot(robot).attachment_site)
    assert np.linalg.norm(tip.xpos - flange.xpos) == pytest.approx(TOOL_LENGTH_M, abs=1e-9)
    # The tool axis is the flange's +z axis.
    assert np.allclose(flange.xmat.reshape(3, 3)[:, 2], axis, atol=1e-12)
    assert data.ncon == 0


@pytest.mark.parametrize("robot", ROBOTS)
def test_holds_home_under_gravity_compensation(robot: str) -> None:
    """ctrl = qfrc_bias (gravity; Coriolis is zero at rest) for 2 s: the arm stays at home
    (joints within 1e-6 rad, tip within 1 µm) and the gravity torques are within the limits."""
    model = build_model(_scene(robot=robot))
    data = _home_data(model)
    n = model.nu
    tip0 = data.site(TOOL_TIP_SITE).xpos.copy()
    hi = model.actuator_ctrlrange[:, 1]
    assert np.all(np.abs(data.qfrc_bias[:n]) < 0.5 * hi)
    for _ in range(2000):
        data.ctrl[:] = data.qfrc_bias[:n]
        mujoco.mj_step(model, data)
    assert np.abs(data.qpos[:n] - home_qpos(model)[:n]).max() < 1e-6
    assert np.linalg.norm(data.site(TOOL_TIP_SITE).xpos - tip0) < 1e-6
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


def test_parameters_are_applied() -> None:
    params = _scene(
        tool=ToolParams(
            pad="sphere",
            k_env_n_per_m=2000.0,
            damping_n_s_per_m=12.0,
            friction=0.5,
            pad_radius_m=0.03,
            contact_solimp=(0.2, 0.9, 0.003, 0.5, 2.0),
            contact_solref=(0.005, 1.0),
        )
    )
    model = build_model(params, timestep_s=0.002)
    j = model.joint(SPONGE_JOINT).id
    assert model.jnt_stiffness[j] == 2000.0
    assert model.dof_damping[model.jnt_dofadr[j]] == 12.0
    pad = model.geom(PAD_GEOM)
    assert pad.friction[0] == 0.5
    assert pad.size[0] == 0.03
    assert np.allclose(pad.solimp, [0.2, 0.9, 0.003, 0.5, 2.0])
    assert np.allclose(pad.solref, [0.005, 1.0])
    assert model.opt.timestep == 0.002
    data = _home_data(model)
    # The pad's lowest point stays at the tool tip when the radius changes.
    lowest = data.geom(PAD_GEOM).xpos[2] - 0.03
    assert lowest == pytest.approx(data.site(TOOL_TIP_SITE).xpos[2], abs=1e-9)


def test_two_models_are_independent() -> None:
    soft = build_model(_scene(tool=ToolParams(pad="sphere", k_env_n_per_m=1000.0)))
    stiff = build_model(
        SceneParams(
            tool=ToolParams(pad="sphere", k_env_n_per_m=5000.0),
            surface=SurfaceParams(kind="sinusoidal"),
        )
    )
    again = build_model(_scene(tool=ToolParams(pad="sphere", k_env_n_per_m=1000.0)))
    j = soft.joint(SPONGE_JOINT).id
    assert soft.jnt_stiffness[j] == 1000.0
    assert stiff.jnt_stiffness[j] == 5000.0
    assert again.jnt_stiffness[j] == 1000.0
    assert soft.nhfield == 0 and stiff.nhfield == 1 and again.nhfield == 0


def test_markers() -> None:
    assert all(mujoco.mj_name2id(build_model(_scene()), 1, b) == -1 for b in MARKER_BODIES)
    model = build_model(_scene(markers=True))
    for name in (*MARKER_BODIES, HAND_BODY):
        body = model.body(name)
        assert model.body_mocapid[body.id] >= 0
        for g in range(body.geomadr[0], body.geomadr[0] + body.geomnum[0]):
            assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
            assert model.geom_rgba[g][3] == 1.0  # opaque: the camera sees them
    assert model.nmocap == 3 and model.nq == 8


def test_camera_is_added_with_its_pose_and_intrinsics() -> None:
    from wiping.scene.camera import CAMERA_NAME, CameraParams

    assert build_model(_scene()).ncam == 0
    params = CameraParams(position_m=(0.2, -0.4, 1.0), look_at_m=(0.6, 0.0, 0.35), fovy_deg=30.0)
    model = build_model(_scene(camera=params))
    cam = model.camera(CAMERA_NAME)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # cameras are placed by mj_camlight
    np.testing.assert_allclose(data.cam_xpos[cam.id], params.position_m, atol=1e-9)
    axis = -data.cam_xmat[cam.id].reshape(3, 3)[:, 2]  # MuJoCo cameras look along -z
    look = np.subtract(params.look_at_m, params.position_m)
    np.testing.assert_allclose(axis, look / np.linalg.norm(look), atol=1e-9)
    assert data.cam_xmat[cam.id].reshape(3, 3)[2, 1] > 0.0  # image up has world +z in it
    assert model.cam_fovy[cam.id] == pytest.approx(30.0)
    assert list(model.cam_resolution[cam.id]) == [160, 120]


_SAME = (
    "nbody", "njnt", "nq", "nv", "nu", "nsite", "nsensor", "nsensordata", "ncam", "nlight",
    "nmocap", "nhfield", "nkey",
)  # fmt: skip
_SAME_ARRAYS = (
    "body_pos", "body_quat", "body_weldid", "dof_armature", "dof_damping", "jnt_stiffness",
    "jnt_range", "site_pos", "actuator_ctrlrange", "key_qpos",
)  # fmt: skip
_SAME_MOVING = ("body_mass", "body_subtreemass", "body_inertia", "body_ipos", "body_iquat")


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("kind", ["flat", "sinusoidal", "cylinder", "bowl"])
def test_without_the_visual_geoms_the_physics_is_the_same(robot: str, kind: str) -> None:
    """``visual=False`` deletes only geoms that neither collide nor carry mass: the bodies,
    joints, sites, sensors, masses and inertias are those of the full model, every geom left
    collides with something, and 1.5 s of the arm falling onto the table from ``home`` (no
    torque, through contacts) gives the same state to the bit. (The masses of static bodies,
    the table's and the markers', do change: they move nothing.)"""
    params = _scene(robot=robot, surface=SurfaceParams(kind=kind), markers=True)
    full, lean = build_model(params), build_model(params, visual=False)
    for name in _SAME:
        assert getattr(lean, name) == getattr(full, name), name
    for name in _SAME_ARRAYS:
        assert np.array_equal(getattr(lean, name), getattr(full, name)), name
    # bodies with a joint on their way to the world (mocap bodies are their own weld roots)
    moving = (full.body_weldid != 0) & (full.body_mocapid < 0)
    for name in _SAME_MOVING:
        assert np.array_equal(getattr(lean, name)[moving], getattr(full, name)[moving]), name
    assert lean.ngeom < full.ngeom
    assert np.all((lean.geom_contype != 0) | (lean.geom_conaffinity != 0))
    states = []
    for m in (full, lean):
        d = _home_data(m)
        contacts = 0
        for _ in range(1500):
            mujoco.mj_step(m, d)
            contacts = max(contacts, int(d.ncon))
        assert contacts > 0  # the fall reached the table or the floor
        states.append(np.concatenate([d.qpos, d.qvel, d.sensordata]))
    assert np.array_equal(states[0], states[1])


def test_discarding_keeps_the_masses_and_the_geoms_a_sensor_names() -> None:
    """What the lean model relies on in MuJoCo's ``discardvisual``: a visual-only geom of a body
    whose mass comes from its geoms goes, its mass stays; one that a sensor names stays."""
    xml = """<mujoco><worldbody><geom type="plane" size="1 1 .1" contype="0" conaffinity="0"/>
    <body name="heavy"><freejoint/><geom size=".1"/>
    <geom size=".05" pos=".2 0 0" contype="0" conaffinity="0"/></body>
    <body name="light"><freejoint/><inertial pos="0 0 0" mass="1" diaginertia=".1 .1 .1"/>
    <geom size=".1"/><geom size=".05" pos=".2 0 0" contype="0" conaffinity="0"/>
    <geom name="seen" size=".05" pos="-.2 0 0" contype="0" conaffinity="0"/></body>
    </worldbody><sensor><contact geom1="seen" data="found"/></sensor></mujoco>"""
    full = mujoco.MjModel.from_xml_string(xml)
    spec = mujoco.MjSpec.from_string(xml)
    strip_visual(spec)
    lean = spec.compile()
    assert (full.ngeom, lean.ngeom) == (6, 3)
    assert lean.geom("seen").id >= 0
    assert np.array_equal(lean.body_mass, full.body_mass)
    assert np.array_equal(lean.body_inertia, full.body_inertia)


@pytest.mark.parametrize("robot", ROBOTS)
def test_contact_filtering(robot: str) -> None:
    """Visual geoms never collide; the pad touches only the table; arm and tool never touch."""
    model = build_model(_scene(robot=robot, markers=True))

    def can_touch(a: int, b: int) -> bool:
        ct, ca = model.geom_contype, model.geom_conaffinity
        return bool((ct[a] & ca[b]) or (ct[b] & ca[a]))

    surface = model.geom(SURFACE_GEOM).id
    pad = model.geom(PAD_GEOM).id
    assert can_touch(pad, surface)
    robot_geoms = [
        g for g in range(model.ngeom) if model.geom_bodyid[g] != model.body(TABLE_BODY).id
    ]
    for g in range(model.ngeom):
        if model.geom_group[g] == 2:
            assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
    for a in robot_geoms:
        for b in robot_geoms:
            assert not can_touch(a, b) or model.geom_bodyid[a] == 0 or model.geom_bodyid[b] == 0
    for g in robot_geoms:
        if model.geom_bodyid[g] != 0 and model.geom_group[g] == 3:
            assert can_touch(g, surface)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"robot": "xyz"}, "robot must be one of 'iiwa14', 'lwr4', 'panda', got 'xyz'"),
        ({"markers": 1}, "markers must be a bool, got 1"),
        ({"surface": "flat"}, "surface must be a SurfaceParams, got str"),
        ({"tool": "sponge"}, "tool must be a ToolParams, got str"),
    ],
)
def test_bad_input(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        SceneParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


@pytest.mark.parametrize("timestep", [0.0, -0.001])
def test_bad_timestep(timestep: float) -> None:
    with pytest.raises(ConfigError) as exc:
        build_model(_scene(), timestep_s=timestep)
    assert str(exc.value) == f"timestep_s must be > 0, got {timestep:g}"


def test_panda_without_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    """The scene of a robot whose optional package is missing: one line naming the extra."""

    def missing(name: str) -> importlib.metadata.Distribution:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    params = _scene(robot="panda")  # the name is valid; the model is what is missing
    with pytest.raises(ModelError) as exc:
        build_model(params)
    assert str(exc.value) == (
        "robot 'panda' needs the optional extra 'robots': pip install -e '.[robots]'"
    )


def test_a_scene_mujoco_cannot_parse_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An element this MuJoCo does not know (as the pad's contact sensor before 3.3.5)."""
    from wiping.scene import builder

    tool = builder.TOOL_XML.read_text().replace("</sensor>", "<no_such_sensor/></sensor>")
    (tmp_path / "tool.xml").write_text(tool)
    monkeypatch.setattr(builder, "TOOL_XML", tmp_path / "tool.xml")
    builder._composed_xml.cache_clear()  # it caches the files it read
    try:
        with pytest.raises(ModelError) as exc:
            build_model(_scene())
    finally:
        builder._composed_xml.cache_clear()
    message = str(exc.value)
    assert message.startswith(
        f"cannot parse the scene with mujoco {mujoco.__version__} (the models need mujoco>=3.3.5): "
    )
    assert "no_such_sensor" in message and "\n" not in message


@pytest.mark.parametrize(("filename", "params"), list(STATIC_SCENES.items()))
def test_static_scene_files_are_up_to_date(filename: str, params: SceneParams) -> None:
    """models/scene*.xml load alone and equal the builder's output (regenerate with
    ``python -m wiping.scene``)."""
    static = mujoco.MjModel.from_xml_path(str(MODELS_DIR / filename))
    built = build_model(params)
    for attr in ("nq", "nv", "nu", "nbody", "ngeom", "nsite", "nsensor", "nkey"):
        assert getattr(static, attr) == getattr(built, attr), attr
    for attr in (
        "body_pos",
        "body_quat",
        "body_mass",
        "body_inertia",
        "geom_size",
        "geom_pos",
        "geom_group",
        "geom_contype",
        "geom_conaffinity",
        "geom_friction",
        "geom_solimp",
        "geom_solref",
        "jnt_range",
        "jnt_stiffness",
        "dof_damping",
        "dof_armature",
        "actuator_ctrlrange",
        "site_pos",
        "key_qpos",
    ):
        assert np.allclose(getattr(static, attr), getattr(built, attr)), attr
    assert static.opt.timestep == built.opt.timestep
    assert static.opt.integrator == built.opt.integrator


@pytest.mark.parametrize("robot", ROBOTS)
def test_static_press_on_flat_table(robot: str) -> None:
    """Tool tip commanded 1 cm into the table: one pad contact, normal force = k_env x compression
    (the spring is pre-loaded by the sponge's weight), the F/T sensor reads it minus the tool
    weight."""
    params = _scene(robot=robot)
    model = build_model(params)
    target = params.work_point - np.array([0.0, 0.0, 0.01])
    data = _press(model, target)
    contacts = _pad_contacts(model, data)
    assert len(contacts) == 1
    f_n = contacts[0][1][0]
    compression = data.joint(SPONGE_JOINT).qpos[0]
    assert compression > 0.004
    assert f_n == pytest.approx(params.tool.k_env_n_per_m * compression, rel=0.02)
    ft_z = data.sensor(FT_FORCE_SENSOR).data[2]
    assert ft_z == pytest.approx(f_n - tool_mass(model) * G, rel=0.02)
    # The soft contact sits slightly inside the table (solimp 0.1 ...), about a millimetre at most.
    assert -2e-3 < data.contact[contacts[0][0]].dist < 0.0


def test_pad_contact_on_height_field() -> None:
    """The pad presses on the sinusoidal height field: contacts exist, the summed normal force
    balances the sponge, and the contact normal follows surface_normal."""
    surface = SurfaceParams(kind="sinusoidal", amplitude_m=0.005, wavelength_m=0.16)
    params = _scene(surface=surface)
    model = build_model(params)
    x = 0.55 + 0.02  # on the rising flank of the sinusoid
    target = np.array([x, 0.0, float(surface_height(surface, x, 0.0)) - 0.008])
    data = _press(model, target)
    contacts = _pad_contacts(model, data)
    assert contacts
    compression = data.joint(SPONGE_JOINT).qpos[0]
    normal_world = np.zeros(3)
    for i, f6 in contacts:
        frame = data.contact[i].frame.reshape(3, 3)
        normal_world += f6[0] * frame[0]
    if model.geom(PAD_GEOM).id == data.contact[contacts[0][0]].geom1:
        normal_world = -normal_world
    # Force on the pad, projected on the tool axis (vertical), balances the (pre-loaded) spring.
    assert normal_world[2] == pytest.approx(params.tool.k_env_n_per_m * compression, rel=0.05)
    pad_centre = data.geom(PAD_GEOM).xpos
    n_expected = surface_normal(surface, pad_centre[0], pad_centre[1])
    cos = normal_world @ n_expected / np.linalg.norm(normal_world)
    assert math.degrees(math.acos(min(1.0, cos))) < 3.0


def test_height_field_takes_over_contact_parameters() -> None:
    params = _scene(
        surface=SurfaceParams(kind="sinusoidal"), tool=ToolParams(pad="sphere", friction=0.4)
    )
    model = build_model(params)
    surface = model.geom(SURFACE_GEOM)
    pad = model.geom(PAD_GEOM)
    assert surface.priority[0] > pad.priority[0]
    assert surface.friction[0] == 0.4
    assert np.allclose(surface.solref, pad.solref)
    assert surface.solimp[0] == pytest.approx(pad.solimp[0] / HFIELD_DMIN_DIVISOR)
    assert np.allclose(surface.solimp[1:], pad.solimp[1:])


@pytest.mark.parametrize("kind", ["flat", "sinusoidal"])
def test_sliding_keeps_contact(kind: str) -> None:
    """Joint-PD tracking of a 0.5 Hz, ±0.12 m stroke 8 mm below the surface (mu = 0.3): the pad
    stays in contact in every step after the first half period (no popping), no force spikes."""
    surface = SurfaceParams(kind=kind)
    model = build_model(_scene(surface=surface))
    amp, omega, depth = 0.12, math.pi, 0.008
    xs = np.linspace(0.55 - amp - 0.01, 0.55 + amp + 0.01, 121)
    qs = np.array(
        [
            _ik_down(model, np.array([x, 0.0, float(surface_height(surface, x, 0.0)) - depth]))
            for x in xs
        ]
    )[:, :7]
    dq_dx = np.gradient(qs, xs, axis=0)
    data = _home_data(model)
    dt = model.opt.timestep
    settle, n = 1500, 3000
    in_contact, forces = [], []
    q_ref = np.empty(7)
    for k in range(settle + n):
        t = max(0, k - settle) * dt
        x = 0.55 + amp * math.sin(omega * t)
        xd = amp * omega * math.cos(omega * t) if k >= settle else 0.0
        for j in range(7):
            q_ref[j] = np.interp(x, xs, qs[:, j])
        qd_ref = np.array([np.interp(x, xs, dq_dx[:, j]) for j in range(7)]) * xd
        data.ctrl[:] = (
            3000.0 * (q_ref - data.qpos[:7]) + 100.0 * (qd_ref - data.qvel[:7]) + data.qfrc_bias[:7]
        )
        mujoco.mj_step(model, data)
        if k >= settle + 1000:
            contacts = _pad_contacts(model, data)
            in_contact.append(bool(contacts))
            forces.append(sum(f6[0] for _, f6 in contacts))
    assert np.mean(in_contact) == 1.0
    f = np.array(forces)
    assert f.max() < 1.5 * f.mean()


def test_main_writes_loadable_scenes(tmp_path: Path) -> None:
    main(["--out-dir", str(tmp_path)])
    for filename, params in STATIC_SCENES.items():
        model = mujoco.MjModel.from_xml_path(str(tmp_path / filename))
        assert model.nkey == 1 and model.nq == build_model(params).nq
    sphere = mujoco.MjModel.from_xml_path(str(tmp_path / "scene_sphere.xml"))
    assert sphere.nq == 8  # the arm and the sponge's slide


@pytest.mark.parametrize("k_env", [1000.0, 3000.0, 5000.0])
def test_sponge_hangs_at_zero_in_free_air(k_env: float) -> None:
    """Tool pointing down, no contact: the pre-loaded sponge rests at q = 0 and F/T z = -m g."""
    model = build_model(_scene(tool=ToolParams(pad="sphere", k_env_n_per_m=k_env)))
    j = model.joint(SPONGE_JOINT).id
    assert model.qpos_spring[model.jnt_qposadr[j]] == pytest.approx(0.05 * G / k_env)
    data = _press(model, np.array([0.55, 0.0, 0.40]), steps=1500)
    assert data.ncon == 0
    assert abs(data.joint(SPONGE_JOINT).qpos[0]) < 2e-6
    assert data.sensor(FT_FORCE_SENSOR).data[2] == pytest.approx(-tool_mass(model) * G, rel=1e-3)


@pytest.mark.parametrize(
    ("surface", "tolerance_deg"),
    [
        (SurfaceParams(kind="cylinder", radius_m=0.3), 0.1),  # a primitive: exact
        (SurfaceParams(kind="bowl", radius_m=0.5), 1.0),  # a height field
    ],
    ids=["cylinder", "bowl"],
)
def test_pad_contact_on_curved_tops(surface: SurfaceParams, tolerance_deg: float) -> None:
    """The pad pressed off-centre on the cylinder (a MuJoCo cylinder primitive) and the bowl (a
    height field with the softened contact): the contact force balances the sponge and points
    along the normal at the foot point of the pad's centre (surface.closest_point)."""
    params = _scene(surface=surface)
    model = build_model(params)
    geom = model.geom(SURFACE_GEOM)
    kind = (
        mujoco.mjtGeom.mjGEOM_CYLINDER
        if surface.kind == "cylinder"
        else mujoco.mjtGeom.mjGEOM_HFIELD
    )
    assert geom.type[0] == kind
    x = 0.55 + 0.08
    data = _press(model, np.array([x, 0.0, float(surface_height(surface, x, 0.0)) - 0.008]))
    contacts = _pad_contacts(model, data)
    assert contacts
    force = np.zeros(3)
    for i, f6 in contacts:
        force += f6[0] * data.contact[i].frame.reshape(3, 3)[0]
    if model.geom(PAD_GEOM).id == data.contact[contacts[0][0]].geom1:
        force = -force
    foot = closest_point(surface, np.array(data.geom(PAD_GEOM).xpos))
    n = surface_normal(surface, foot[0], foot[1])
    angle = math.degrees(math.acos(min(1.0, float(force @ n) / np.linalg.norm(force))))
    assert angle < tolerance_deg
    compression = data.joint(SPONGE_JOINT).qpos[0]
    axis = -data.site("tcp").xmat.reshape(3, 3)[:, 2]  # up the tool axis
    assert float(force @ axis) == pytest.approx(params.tool.k_env_n_per_m * compression, rel=0.05)
