"""Tests of wiping.viz.rerun_log: geometry conversion, display-rate batching, .rrd round trip."""

from __future__ import annotations

import math
import socket
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from wiping.errors import ConfigError, WipingError
from wiping.viz import rerun_log as rl
from wiping.viz.rerun_log import (
    GeomEntity,
    RerunRecorder,
    hfield_mesh,
    model_geometry,
    moving_bodies,
)

# A self-contained model with every geom type the converter handles, a collision-only geom
# (group 3), an unnamed body, a static body and a mocap marker.
XML = """
<mujoco model="viz_test">
  <option timestep="0.001"/>
  <asset>
    <hfield name="bumps" nrow="3" ncol="4" size="0.3 0.2 0.05 0.01"
            elevation="0 0.2 0.4 0.6  0.1 0.3 0.5 0.7  0.2 0.4 0.6 1.0"/>
    <mesh name="tet" vertex="0 0 0  0.05 0 0  0 0.05 0  0 0 0.05"/>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="table" pos="0.55 0 0.1">
      <geom name="surface" type="box" size="0.3 0.3 0.1" rgba="0.6 0.4 0.2 1"/>
      <geom name="bumps" type="hfield" hfield="bumps" pos="0 0 0.1"/>
    </body>
    <body name="base">
      <geom name="base_geom" type="cylinder" size="0.06 0.05" pos="0 0 0.05"/>
      <body name="link1" pos="0 0 0.1">
        <joint name="joint1" type="hinge" axis="0 0 1"/>
        <geom name="l1" type="capsule" size="0.04 0.1" pos="0 0 0.1" material="red"/>
        <geom name="l1_col" type="box" size="0.05 0.05 0.1" group="3"/>
        <body name="link2" pos="0 0 0.2">
          <joint name="joint2" type="hinge" axis="0 1 0"/>
          <geom name="l2" type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
          <body pos="0.3 0 0">
            <joint type="hinge" axis="0 1 0"/>
            <geom type="ellipsoid" size="0.03 0.02 0.01"/>
            <geom type="sphere" size="0.02" pos="0.05 0 0"/>
            <geom type="mesh" mesh="tet"/>
          </body>
        </body>
      </body>
    </body>
    <body name="marker1" mocap="true" pos="0.5 0.2 0.3">
      <geom name="marker1" type="sphere" size="0.02" contype="0" conaffinity="0"
            rgba="0 1 0 0.5"/>
    </body>
  </worldbody>
</mujoco>
"""

MOVING = ("link1", "link2", "body5", "marker1")
PLOT_PATHS = (
    rl.FORCE_MEASURED,
    rl.FORCE_REFERENCE,
    rl.FORCE_TRUE,
    rl.ERROR,
    rl.TOOL_HEIGHT,
    rl.TUTOR_FORCE,
)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(XML)


def _values(batch: Any) -> list:
    return list(batch.as_arrow_array().to_pylist())


def _by_path(model: mujoco.MjModel, groups: tuple[int, ...] = (0, 1, 2)) -> dict[str, GeomEntity]:
    return {ge.path: ge for ge in model_geometry(model, groups)}


# ---------------------------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------------------------


def test_model_geometry_archetype_per_geom_type(model: mujoco.MjModel) -> None:
    kinds = {p: type(ge.shape).__name__ for p, ge in _by_path(model).items()}
    assert kinds == {
        "world/bodies/world/floor": "Boxes3D",
        "world/bodies/table/surface": "Boxes3D",
        "world/bodies/table/bumps": "Mesh3D",
        "world/bodies/base/base_geom": "Cylinders3D",
        "world/bodies/link1/l1": "Capsules3D",
        "world/bodies/link2/l2": "Capsules3D",
        "world/bodies/body5/geom7": "Ellipsoids3D",
        "world/bodies/body5/geom8": "Ellipsoids3D",
        "world/bodies/body5/geom9": "Mesh3D",
        "world/bodies/marker1/marker1": "Ellipsoids3D",
    }


def test_collision_group_skipped_by_default_and_included_on_request(model: mujoco.MjModel) -> None:
    assert "world/bodies/link1/l1_col" not in _by_path(model)
    assert "world/bodies/link1/l1_col" in _by_path(model, (0, 1, 2, 3))


def test_capsule_is_shifted_to_start_at_minus_half_length(model: mujoco.MjModel) -> None:
    ge = _by_path(model)["world/bodies/link1/l1"]
    shape = ge.shape
    assert _values(shape.lengths) == pytest.approx([0.2])
    assert _values(shape.radii) == pytest.approx([0.04])
    assert _values(shape.translations) == [pytest.approx([0.0, 0.0, -0.1])]
    # geom pose in the body: MuJoCo pos, quaternion converted wxyz -> xyzw
    assert _values(ge.transform.translation) == [pytest.approx([0.0, 0.0, 0.1])]
    assert _values(ge.transform.quaternion) == [pytest.approx([0.0, 0.0, 0.0, 1.0])]


def test_fromto_capsule_pose_is_rotated_to_its_axis(model: mujoco.MjModel) -> None:
    ge = _by_path(model)["world/bodies/link2/l2"]
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "l2")
    w, x, y, z = model.geom_quat[gid]
    assert _values(ge.transform.quaternion) == [pytest.approx([x, y, z, w], abs=1e-6)]
    # the rotated +z axis is the capsule's axis, world ±x
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[gid])
    np.testing.assert_allclose(np.abs(R.reshape(3, 3)[:, 2]), [1.0, 0.0, 0.0], atol=1e-9)


def test_plane_is_a_thin_box_and_infinite_plane_gets_default_extent(model: mujoco.MjModel) -> None:
    shape = _by_path(model)["world/bodies/world/floor"].shape
    half = rl.PLANE_INFINITE_HALF
    assert _values(shape.half_sizes) == [pytest.approx([half, half, rl.PLANE_HALF_THICKNESS])]
    assert _values(shape.centers) == [pytest.approx([0.0, 0.0, -rl.PLANE_HALF_THICKNESS])]


def test_body_pose_times_geom_transform_is_mujocos_geom_pose(model: mujoco.MjModel) -> None:
    """The two-level hierarchy (body pose in world, static geom pose in body) reproduces
    MuJoCo's world geom poses."""
    data = mujoco.MjData(model)
    data.qpos[:] = [0.3, -0.7, 1.1]
    mujoco.mj_kinematics(model, data)
    for ge in model_geometry(model):
        (xyzw,) = _values(ge.transform.quaternion)
        (pos,) = _values(ge.transform.translation)
        q_geom = np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])
        q_world = np.zeros(4)
        mujoco.mju_mulQuat(q_world, data.xquat[ge.body], q_geom)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, q_world)
        p_world = data.xpos[ge.body] + data.xmat[ge.body].reshape(3, 3) @ pos
        np.testing.assert_allclose(p_world, data.geom_xpos[ge.geom], atol=1e-6)
        np.testing.assert_allclose(R, data.geom_xmat[ge.geom], atol=1e-6)


def test_colours_follow_geom_rgba_or_material(model: mujoco.MjModel) -> None:
    geoms = _by_path(model)
    # l1 has material "red" and the default geom rgba -> the material colour
    assert _values(geoms["world/bodies/link1/l1"].shape.colors) == [0xFF0000FF]
    # marker: rgba (0, 1, 0, 0.5)
    assert _values(geoms["world/bodies/marker1/marker1"].shape.colors) == [0x00FF0080]


def test_hfield_mesh_grid_and_winding(model: mujoco.MjModel) -> None:
    verts, tris = hfield_mesh(model, 0)
    assert verts.shape == (12, 3)
    assert tris.shape == (2 * 2 * 3, 3)
    # row 0 is y = -sy, column 0 is x = -sx; z = sz * hfield_data (row-major)
    np.testing.assert_allclose(verts[0, :2], [-0.3, -0.2])
    np.testing.assert_allclose(verts[11, :2], [0.3, 0.2])
    np.testing.assert_allclose(verts[:, 2], 0.05 * model.hfield_data, rtol=1e-6)
    # every triangle winds counter-clockwise seen from +z (normal points up)
    e1 = verts[tris[:, 1]] - verts[tris[:, 0]]
    e2 = verts[tris[:, 2]] - verts[tris[:, 0]]
    assert np.all(np.cross(e1, e2)[:, 2] > 0)


def test_hfield_mesh_matches_mujoco_collision_surface(model: mujoco.MjModel) -> None:
    """Rays cast down onto the height field hit it at the mesh's heights (MuJoCo's own
    geometry), so the row/column convention is the engine's."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "bumps")
    verts, tris = hfield_mesh(model, 0)
    origin = data.geom_xpos[gid]
    hit = np.zeros(1, dtype=np.int32)
    # vertices moved 1 % towards the centre (rays on the rim may miss) and triangle centroids
    probes = np.vstack([verts * [0.99, 0.99, 1.0], verts[tris].mean(axis=1)])
    for v in probes:
        start = origin + [v[0], v[1], 0.06]  # just above the field's top (sz = 0.05)
        dist = mujoco.mj_ray(model, data, start, np.array([0.0, 0.0, -1.0]), None, 1, -1, hit)
        assert hit[0] == gid
        # the mesh is exact at vertices and linear in between, as MuJoCo's prisms
        z_mesh = _mesh_height(verts, tris, v[0], v[1])
        assert 0.06 - dist == pytest.approx(z_mesh, abs=1e-6)


def _mesh_height(verts: np.ndarray, tris: np.ndarray, x: float, y: float) -> float:
    for tri in verts[tris]:
        a, b, c = tri
        m = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
        u, w = np.linalg.solve(m, [x - a[0], y - a[1]])
        if u >= -1e-9 and w >= -1e-9 and u + w <= 1 + 1e-9:
            return float(a[2] + u * (b[2] - a[2]) + w * (c[2] - a[2]))
    raise AssertionError(f"({x}, {y}) outside the mesh")


def test_moving_bodies_are_jointed_or_mocap(model: mujoco.MjModel) -> None:
    names = [model.body(int(b)).name or f"body{int(b)}" for b in moving_bodies(model)]
    assert names == list(MOVING)


def test_wxyz_to_xyzw() -> None:
    np.testing.assert_array_equal(rl.wxyz_to_xyzw(np.array([1.0, 2.0, 3.0, 4.0])), [2, 3, 4, 1])
    np.testing.assert_array_equal(rl.wxyz_to_xyzw(np.eye(4))[0], [0, 0, 0, 1])


def test_entity_name_sanitises() -> None:
    assert rl.entity_name("left arm/link 1", "x") == "left_arm_link_1"
    assert rl.entity_name("", "body7") == "body7"


# ---------------------------------------------------------------------------------------------
# recording and reading back
# ---------------------------------------------------------------------------------------------


def _simulate(
    model: mujoco.MjModel, rec: RerunRecorder, steps: int, force: float = 1.0
) -> tuple[list[float], dict[str, list[np.ndarray]]]:
    """Drive the joints and the mocap marker kinematically and record everything each step.
    Returns the frame times and the xquat (wxyz) of each moving body at those frames."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    frame_t: list[float] = []
    quats: dict[str, list[np.ndarray]] = defaultdict(list)
    for k in range(steps):
        t = k * model.opt.timestep
        data.time = t
        data.qpos[:] = np.sin(t * np.arange(1, model.nq + 1))
        data.mocap_pos[0] = [0.5 + 0.1 * math.sin(t), 0.2, 0.3]
        mujoco.mj_kinematics(model, data)
        if rec.record_frame(t, data):
            frame_t.append(t)
            for b, name in zip(moving_bodies(model), MOVING, strict=True):
                quats[name].append(np.array(data.xquat[b]))
        rec.record_scalars(
            t,
            force_measured=force + 0.01 * rng.standard_normal(),
            force_reference=10.0,
            force_true=force,
            error=0.1,
            tool_height=float(data.xpos[5, 2]),
            tutor_force=0.0,
        )
        rec.record_force_arrow(t, data.xpos[5], [0.0, 0.0, 10.0])
        if k % 250 == 0:
            rec.record_path(f"period_{k // 250}", np.column_stack([np.linspace(0, 1, 20)] * 3))
    return frame_t, quats


def _temporal_rows(path: Path) -> dict[str, int]:
    rows: dict[str, int] = defaultdict(int)
    for chunk in RrdReader(path).stream().to_chunks():
        if not chunk.is_static:
            rows[chunk.entity_path] += chunk.num_rows
    return dict(rows)


def _static_paths(path: Path) -> set[str]:
    return {c.entity_path for c in RrdReader(path).stream().to_chunks() if c.is_static}


def _column(path: Path, entity: str, component: str) -> tuple[list, list]:
    """(sim_time in s, values) of one temporal component of an entity, sorted by time."""
    times: list = []
    values: list = []
    for chunk in RrdReader(path).stream().to_chunks():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        if component not in rb.schema.names:
            continue
        times += [t.total_seconds() for t in rb.column(rl.TIMELINE).to_pylist()]
        values += rb.column(component).to_pylist()
    order = np.argsort(times, kind="stable")
    return [times[i] for i in order], [values[i] for i in order]


@pytest.fixture(scope="module")
def saved(model: mujoco.MjModel, tmp_path_factory: pytest.TempPathFactory) -> dict:
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    steps = 1000
    rec = RerunRecorder(
        model, "wiping_test", "save", path=path, recording_id="rec-a", buffer_frames=7
    )
    rec.log_static()
    frame_t, quats = _simulate(model, rec, steps)
    rec.record_marker(0.5, "gesture", [0.5, 0.0, 0.3])
    rec.close()
    return {"path": path, "steps": steps, "frame_t": frame_t, "quats": quats, "rec": rec}


def test_rrd_has_one_recording_and_a_blueprint(saved: dict) -> None:
    reader = RrdReader(saved["path"])
    (entry,) = reader.recordings()
    assert entry.application_id == "wiping_test"
    assert entry.recording_id == "rec-a"
    assert len(reader.blueprints()) == 1


def test_rrd_contains_geometry_bodies_arrow_path_and_every_plot(saved: dict) -> None:
    static = _static_paths(saved["path"])
    for p in (
        "/world",
        "/world/bodies/table",
        "/world/bodies/table/surface",
        "/world/bodies/table/bumps",
        "/world/bodies/link1/l1",
        "/world/bodies/marker1/marker1",
        "/world/bodies/body5/geom9",
    ):
        assert p in static, p
    rows = _temporal_rows(saved["path"])
    expected_frames = math.floor((saved["steps"] - 1) * 0.001 * 30 + 1e-9) + 1
    assert expected_frames == 30
    for name in MOVING:
        assert rows[f"/{rl.BODIES}/{name}"] == expected_frames
    assert rows[f"/{rl.CONTACT_FORCE}"] == expected_frames
    for p in PLOT_PATHS:
        assert rows[f"/{p}"] == saved["steps"]
    assert {f"/{rl.DMP_PATH}/period_{i}" for i in range(4)} <= rows.keys()
    assert rows[f"/{rl.MARKERS}/gesture"] == 1
    # static bodies are not re-sent per frame
    assert "/world/bodies/table" not in rows
    assert saved["rec"].counts.frames == expected_frames


def test_display_frames_are_on_the_30hz_grid(saved: dict) -> None:
    times, _ = _column(saved["path"], "/world/bodies/link2", "Transform3D:translation")
    assert times == pytest.approx(saved["frame_t"])
    expected = [math.ceil(k / 30 / 0.001 - 1e-6) * 0.001 for k in range(30)]
    assert times == pytest.approx(expected)


def test_body_rotation_is_logged_xyzw_with_translation(saved: dict) -> None:
    _, q = _column(saved["path"], "/world/bodies/link2", "Transform3D:quaternion")
    _, p = _column(saved["path"], "/world/bodies/link2", "Transform3D:translation")
    assert len(q) == len(p) == len(saved["frame_t"])
    for got, wxyz in zip(q, saved["quats"]["link2"], strict=True):
        np.testing.assert_allclose(got[0], [wxyz[1], wxyz[2], wxyz[3], wxyz[0]], atol=1e-6)


def test_force_arrow_is_scaled(saved: dict) -> None:
    _, vectors = _column(saved["path"], "/world/contact_force", "Arrows3D:vectors")
    np.testing.assert_allclose(vectors[0][0], [0.0, 0.0, 10.0 * 0.01], atol=1e-6)


def test_scalar_values_round_trip(saved: dict) -> None:
    times, values = _column(saved["path"], "/plots/force/true", "Scalars:scalars")
    assert times == pytest.approx([k * 0.001 for k in range(saved["steps"])])
    assert [v[0] for v in values] == pytest.approx([1.0] * saved["steps"])


def test_two_recorders_in_one_process_do_not_mix(model: mujoco.MjModel, tmp_path: Path) -> None:
    pa, pb = tmp_path / "a.rrd", tmp_path / "b.rrd"
    ra = RerunRecorder(model, "app_a", "save", path=pa)
    rb = RerunRecorder(model, "app_b", "save", path=pb)
    ra.log_static()
    rb.log_static()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for k in range(200):  # interleaved calls, different values and lengths
        t = k * 0.001
        ra.record_scalars(t, force_measured=1.0)
        ra.record_frame(t, data)
        if k < 100:
            rb.record_scalars(t, force_measured=2.0, error=-1.0)
            rb.record_frame(t, data)
    ra.close()
    rb.close()
    (ea,), (eb,) = RrdReader(pa).recordings(), RrdReader(pb).recordings()
    assert (ea.application_id, eb.application_id) == ("app_a", "app_b")
    assert ea.recording_id != eb.recording_id
    _, va = _column(pa, "/plots/force/measured", "Scalars:scalars")
    _, vb = _column(pb, "/plots/force/measured", "Scalars:scalars")
    assert [v[0] for v in va] == [1.0] * 200
    assert [v[0] for v in vb] == [2.0] * 100
    rows_a, rows_b = _temporal_rows(pa), _temporal_rows(pb)
    assert "/plots/error" not in rows_a
    assert rows_b["/plots/error"] == 100
    assert rows_a["/world/bodies/link1"] == 6  # 0.199 s at 30 Hz
    assert rows_b["/world/bodies/link1"] == 3  # 0.099 s


def test_sparse_series_extra_keys_and_scalar_rate(model: mujoco.MjModel, tmp_path: Path) -> None:
    path = tmp_path / "s.rrd"
    rec = RerunRecorder(model, "s", "save", path=path, scalar_rate_hz=100.0, buffer_samples=13)
    for k in range(100):
        t = k * 0.001
        rec.record_scalars(t, force_measured=float(k))
        if k % 20 == 0:  # same time stamp, second call: kept at a tick
            rec.record_scalars(t, tutor_force=-float(k), phase=0.5)
    rec.close()
    rows = _temporal_rows(path)
    assert rows["/plots/force/measured"] == 10  # ticks at 0, 10, ..., 90 ms
    assert rows["/plots/tutor_force"] == 5
    assert rows[f"/{rl.PLOT_EXTRA}/phase"] == 5
    times, values = _column(path, "/plots/force/measured", "Scalars:scalars")
    assert times == pytest.approx([k * 0.01 for k in range(10)])
    assert [v[0] for v in values] == [float(10 * k) for k in range(10)]
    assert rec.counts.samples == {"force_measured": 10, "tutor_force": 5, "phase": 5}


def test_scalar_blocks_round_trip_and_check_shapes(model: mujoco.MjModel, tmp_path: Path) -> None:
    path = tmp_path / "blk.rrd"
    rec = RerunRecorder(model, "b", "save", path=path, buffer_samples=10)
    t = np.arange(8) * 1e-3
    buf = np.zeros(8)
    for block in range(3):  # the same buffer reused: the recorder must copy it
        buf[:] = block
        rec.record_scalar_block(t + 8e-3 * block, force_measured=buf, error=-buf)
    with pytest.raises(ConfigError) as err:
        rec.record_scalar_block(t, force_measured=np.zeros(3))
    assert str(err.value) == "force_measured must have 8 values like t, got 3"
    rec.close()
    times, values = _column(path, "/plots/force/measured", "Scalars:scalars")
    assert times == pytest.approx(list(np.arange(24) * 1e-3))
    assert [v[0] for v in values] == [0.0] * 8 + [1.0] * 8 + [2.0] * 8
    assert _temporal_rows(path)["/plots/error"] == 24


def test_record_frame_skips_between_ticks(model: mujoco.MjModel, tmp_path: Path) -> None:
    rec = RerunRecorder(model, "m", "save", rate_hz=10.0, path=tmp_path / "f.rrd")
    data = mujoco.MjData(model)
    taken = [rec.record_frame(k * 0.01, data) for k in range(25)]
    assert [k for k, ok in enumerate(taken) if ok] == [0, 10, 20]
    # a step larger than the display period takes a frame every call
    assert rec.record_frame(0.35, data)
    assert rec.record_frame(0.5, data)
    rec.close()


def test_disabled_recorder_does_nothing(model: mujoco.MjModel) -> None:
    rec = RerunRecorder(model, "off", None)
    data = mujoco.MjData(model)
    rec.log_static()
    assert rec.rec is None
    assert not rec.record_frame(0.0, data)
    rec.record_scalars(0.0, force_measured=1.0)
    assert not rec.record_force_arrow(0.0, [0, 0, 0], [0, 0, 1])
    rec.record_path("p", [[0, 0, 0], [1, 1, 1]])
    rec.close()
    assert rec.counts.frames == 0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_serve_mode_does_not_block(model: mujoco.MjModel) -> None:
    rec = RerunRecorder(model, "srv", "serve", grpc_port=_free_port(), web_port=_free_port())
    assert rec.url is not None and rec.url.startswith("rerun+http://")
    rec.log_static()
    rec.record_scalars(0.0, force_measured=1.0)
    rec.close()


def test_spawn_without_display_is_a_clear_error(
    model: mujoco.MjModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if not sys.platform.startswith("linux"):
        pytest.skip("display detection is Linux-only")
    with pytest.raises(WipingError, match=r"rerun mode 'spawn' needs a display"):
        RerunRecorder(model, "sp", "spawn")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"mode": "web"},
            "mode must be one of 'save', 'spawn', 'serve', 'memory', got 'web'",
        ),
        ({"mode": "save"}, "path must be a file name ending in .rrd, got None"),
        ({"mode": "save", "path": "x.mp4"}, "path must be a file name ending in .rrd, got 'x.mp4'"),
        ({"mode": "memory", "rate_hz": 0.0}, "rate_hz must be > 0, got 0"),
        ({"mode": "memory", "force_scale": -1.0}, "force_scale must be > 0, got -1"),
        ({"mode": "memory", "buffer_frames": 0}, "buffer_frames must be >= 1, got 0"),
    ],
)
def test_bad_options_are_config_errors(model: mujoco.MjModel, kwargs: dict, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        RerunRecorder(model, "bad", **kwargs)
    assert str(err.value) == message


def test_bad_path_points_are_config_errors(model: mujoco.MjModel, tmp_path: Path) -> None:
    rec = RerunRecorder(model, "m", "save", path=tmp_path / "p.rrd")
    with pytest.raises(ConfigError, match=r"^points must be a finite \(N, 3\) array"):
        rec.record_path("p", [[0.0, 1.0]])
    with pytest.raises(ConfigError, match=r"^points must have at least 2 rows, got 1$"):
        rec.record_path("p", [[0.0, 1.0, 2.0]])
    rec.close()


def test_blueprint_has_scene_and_plots(model: mujoco.MjModel) -> None:
    bp = RerunRecorder(model, "m", None).blueprint()
    assert isinstance(bp, rr.blueprint.Blueprint)


def test_cost_benchmark_runs_and_reports_every_variant() -> None:
    """Smoke test of wiping.viz.bench (no timing assertion: only that it runs and reports)."""
    from wiping.viz import bench

    out = bench.run(seconds=0.05, repeats=1)
    for variant in ("bare", "tick", "tick_250hz"):
        assert out[f"viz_{variant}_step_us"] > 0
        assert out[f"viz_{variant}_rec_step_us"] > 0
        assert math.isfinite(out[f"viz_{variant}_rec_cost_frac"])
        assert out[f"viz_{variant}_rrd_mb_per_sim_min"] > 0
    assert bench.chain_model().nbody == 12


def test_second_serve_recorder_joins_the_first_server(model: mujoco.MjModel) -> None:
    first = RerunRecorder(model, "srv2", "serve", grpc_port=_free_port(), web_port=_free_port())
    second = RerunRecorder(model, "srv2", "serve", serve_url=first.url)
    assert second.url == first.url
    second.record_scalars(0.0, force_measured=1.0)
    second.close()
    first.close()


def test_second_web_viewer_on_a_busy_port_is_a_clear_error(model: mujoco.MjModel) -> None:
    web = _free_port()
    first = RerunRecorder(model, "srv3", "serve", grpc_port=_free_port(), web_port=web)
    with pytest.raises(WipingError, match=r"^rerun mode 'serve': cannot start the viewer server"):
        RerunRecorder(model, "srv3", "serve", grpc_port=_free_port(), web_port=web)
    first.close()
