"""Tests of wiping.viz.recorder: batching, and .rrd files read back (the throttle:
test_viz_frames.py; the options and the sink: test_viz_sink.py)."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader
from viz_model import MOVING, XML

from wiping.errors import ConfigError
from wiping.viz import layout
from wiping.viz.geometry import BODIES, moving_bodies
from wiping.viz.recorder import RerunRecorder
from wiping.viz.sink import RerunParams

PLOT_PATHS = (
    layout.FORCE_MEASURED,
    layout.FORCE_REFERENCE,
    layout.FORCE_TRUE,
    layout.ERROR,
    layout.TOOL_HEIGHT,
    layout.TUTOR_FORCE,
)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(XML)


def _save(path: Path, **kwargs: object) -> RerunParams:
    return RerunParams(mode="save", path=path, **kwargs)


def _simulate(
    model: mujoco.MjModel, rec: RerunRecorder, steps: int, force: float = 1.0
) -> tuple[list[float], dict[str, list[np.ndarray]]]:
    """Drive the joints and the mocap marker kinematically, a frame whenever one is due, the six
    series kept per step and sent at the end, a path every 250 steps. Returns the frame times
    and the xquat (wxyz) of each moving body at those frames."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    frame_t: list[float] = []
    quats: dict[str, list[np.ndarray]] = defaultdict(list)
    t_all = np.arange(steps) * model.opt.timestep
    height = np.zeros(steps)
    for k, t in enumerate(t_all):
        data.time = t
        data.qpos[:] = np.sin(t * np.arange(1, model.nq + 1))
        data.mocap_pos[0] = [0.5 + 0.1 * math.sin(t), 0.2, 0.3]
        mujoco.mj_kinematics(model, data)
        height[k] = data.xpos[5, 2]
        if rec.frame_due(t):
            rec.record_frame(t, data, data.xpos[5], [0.0, 0.0, 10.0])
            frame_t.append(float(t))
            for b, name in zip(moving_bodies(model), MOVING, strict=True):
                quats[name].append(np.array(data.xquat[b]))
        if k % 250 == 0:
            points = np.column_stack([np.linspace(0, 1, 20)] * 3)
            rec.record_path(f"period_{k // 250}", points, t=float(t))
    rec.record_series(
        t_all,
        force_measured=force + 0.01 * rng.standard_normal(steps),
        force_reference=np.full(steps, 10.0),
        force_true=np.full(steps, force),
        error=np.full(steps, 0.1),
        tool_height=height,
        tutor_force=np.zeros(steps),
    )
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
        times += [t.total_seconds() for t in rb.column(layout.TIMELINE).to_pylist()]
        values += rb.column(component).to_pylist()
    order = np.argsort(times, kind="stable")
    return [times[i] for i in order], [values[i] for i in order]


@pytest.fixture(scope="module")
def saved(model: mujoco.MjModel, tmp_path_factory: pytest.TempPathFactory) -> dict:
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    steps = 1000
    rec = RerunRecorder(
        model,
        _save(path, buffer_frames=7),
        application_id="wiping_test",
        recording_id="rec-a",
    )
    frame_t, quats = _simulate(model, rec, steps)
    rec.close()
    return {"path": path, "steps": steps, "frame_t": frame_t, "quats": quats}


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
    # a frame every 34 steps (the first step at least 1/30 s after the previous frame)
    assert len(saved["frame_t"]) == 30
    for name in MOVING:
        assert rows[f"/{BODIES}/{name}"] == 30
    assert rows[f"/{layout.CONTACT_FORCE}"] == 30
    for p in PLOT_PATHS:
        assert rows[f"/{p}"] == saved["steps"]
    assert {f"/{layout.DMP_PATH}/period_{i}" for i in range(4)} <= rows.keys()
    # static bodies are not re-sent per frame
    assert "/world/bodies/table" not in rows


def test_display_frames_keep_at_least_one_display_period_apart(saved: dict) -> None:
    times, _ = _column(saved["path"], "/world/bodies/link2", "Transform3D:translation")
    assert times == pytest.approx(saved["frame_t"])
    assert times == pytest.approx([k * 0.034 for k in range(30)])
    arrow_t, _ = _column(saved["path"], "/world/contact_force", "Arrows3D:vectors")
    assert arrow_t == pytest.approx(times)


def test_body_rotation_is_logged_xyzw_with_translation(saved: dict) -> None:
    _, q = _column(saved["path"], "/world/bodies/link2", "Transform3D:quaternion")
    _, p = _column(saved["path"], "/world/bodies/link2", "Transform3D:translation")
    assert len(q) == len(p) == len(saved["frame_t"])
    for got, wxyz in zip(q, saved["quats"]["link2"], strict=True):
        np.testing.assert_allclose(got[0], [wxyz[1], wxyz[2], wxyz[3], wxyz[0]], atol=1e-6)


def test_force_arrow_is_scaled(saved: dict) -> None:
    _, vectors = _column(saved["path"], "/world/contact_force", "Arrows3D:vectors")
    np.testing.assert_allclose(vectors[0][0], [0.0, 0.0, 10.0 * 0.01], atol=1e-6)


def test_series_values_round_trip(saved: dict) -> None:
    times, values = _column(saved["path"], "/plots/force/true", "Scalars:scalars")
    assert times == pytest.approx([k * 0.001 for k in range(saved["steps"])])
    assert [v[0] for v in values] == pytest.approx([1.0] * saved["steps"])


def test_two_recorders_in_one_process_do_not_mix(model: mujoco.MjModel, tmp_path: Path) -> None:
    pa, pb = tmp_path / "a.rrd", tmp_path / "b.rrd"
    ra = RerunRecorder(model, _save(pa), application_id="app_a")
    rb = RerunRecorder(model, _save(pb), application_id="app_b")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for k in range(200):  # interleaved calls, different lengths
        t = k * 0.001
        if ra.frame_due(t):
            ra.record_frame(t, data, [0, 0, 0], [0, 0, 1])
        if k < 100 and rb.frame_due(t):
            rb.record_frame(t, data, [0, 0, 0], [0, 0, 2])
    t = np.arange(200) * 0.001
    ra.record_series(t, force_measured=np.ones(200))
    rb.record_series(t[:100], force_measured=np.full(100, 2.0), error=np.full(100, -1.0))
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
    assert rows_a["/world/bodies/link1"] == 6  # 0, 34, ..., 170 ms
    assert rows_b["/world/bodies/link1"] == 3  # 0, 34, 68 ms


def test_record_series_copies_and_checks_names_and_lengths(
    model: mujoco.MjModel, tmp_path: Path
) -> None:
    path = tmp_path / "s.rrd"
    rec = RerunRecorder(model, _save(path))
    t = np.arange(8) * 1e-3
    buf = np.arange(8.0)
    with pytest.raises(ConfigError) as err:
        rec.record_series(t, force_measured=np.zeros(3))
    assert str(err.value) == "force_measured must have 8 values like t, got 3"
    with pytest.raises(ConfigError) as err:
        rec.record_series(t, phase=buf)
    assert str(err.value) == (
        "series must be one of force_measured, force_reference, force_true, error, "
        "tool_height, tutor_force, omega_estimate, omega_true, normal_force, tool_axis_error, "
        "normal_estimate_error, got 'phase'"
    )
    rec.record_series(t, force_measured=buf, error=-buf)
    buf[:] = 99.0  # the recorder has sent its own copy
    rec.record_series(t[:0], force_measured=buf[:0])  # nothing to send
    rec.close()
    times, values = _column(path, "/plots/force/measured", "Scalars:scalars")
    assert times == pytest.approx(list(t))
    assert [v[0] for v in values] == list(np.arange(8.0))
    assert _temporal_rows(path)["/plots/error"] == 8


def test_bad_path_points_are_config_errors(model: mujoco.MjModel, tmp_path: Path) -> None:
    rec = RerunRecorder(model, _save(tmp_path / "p.rrd"))
    with pytest.raises(ConfigError, match=r"^points must be a finite \(N, 3\) array"):
        rec.record_path("p", [[0.0, 1.0]], t=0.0)
    with pytest.raises(ConfigError, match=r"^points must have at least 2 rows, got 1$"):
        rec.record_path("p", [[0.0, 1.0, 2.0]], t=0.0)
    rec.close()


def test_cost_benchmark_runs_and_reports_every_variant() -> None:
    """Smoke test of wiping.viz.bench (no timing assertion: only that it runs and reports)."""
    from wiping.viz import bench

    out = bench.run(seconds=0.05, repeats=1)
    for variant in ("bare", "tick"):
        assert out[f"viz_{variant}_step_us"] > 0
        assert out[f"viz_{variant}_rec_step_us"] > 0
        assert math.isfinite(out[f"viz_{variant}_rec_cost_frac"])
        assert out[f"viz_{variant}_rrd_mb_per_sim_min"] > 0
    assert bench.chain_model().nbody == 12


def test_normals_are_arrows_at_their_times_and_switch_the_blueprint(
    model: mujoco.MjModel, tmp_path: Path
) -> None:
    path = tmp_path / "n.rrd"
    rec = RerunRecorder(model, _save(path, normal_length=0.1))
    t = np.array([0.0, 0.1, 0.2])
    n = np.tile([0.0, 0.6, 0.8], (3, 1))
    up = np.tile([0.0, 0.0, 1.0], (3, 1))
    rec.record_normals(t, np.zeros((3, 3)), tool_axis=up, estimated=n, true=n)
    rec.record_series(t, normal_force=np.ones(3), tool_axis_error=np.full(3, 36.87))
    with pytest.raises(ConfigError, match=r"^true must have shape \(3, 3\), got \(2, 3\)$"):
        rec.record_normals(t, np.zeros((3, 3)), tool_axis=up, estimated=n, true=n[:2])
    rec.close()
    times, vectors = _column(path, f"/{layout.NORMAL_ESTIMATED}", "Arrows3D:vectors")
    assert times == pytest.approx(list(t))
    np.testing.assert_allclose(vectors[0][0], [0.0, 0.06, 0.08], atol=1e-6)
    rows = _temporal_rows(path)
    assert rows[f"/{layout.NORMAL_TOOL_AXIS}"] == rows[f"/{layout.NORMAL_TRUE}"] == 3
    assert rows[f"/{layout.NORMAL_FORCE}"] == rows[f"/{layout.TOOL_AXIS_ERROR}"] == 3
    # the second blueprint, with the normal plots, is the active one
    assert len(RrdReader(path).blueprints()) == 2
    assert isinstance(layout.blueprint(normals=True), rr.blueprint.Blueprint)


def test_camera_frames_are_images_with_detection_boxes_and_3d_markers(
    model: mujoco.MjModel, tmp_path: Path
) -> None:
    path = tmp_path / "cam.rrd"
    rec = RerunRecorder(model, _save(path))
    rgb = np.zeros((120, 160, 3), dtype=np.uint8)
    nan = np.full(2, np.nan)
    for k in range(3):
        pixels = np.array([[80.0, 60.0], nan if k == 1 else [90.0, 50.0]])
        boxes = np.array(
            [[75.0, 55.0, 85.0, 65.0], np.full(4, np.nan) if k == 1 else [86, 46, 94, 54]]
        )
        found = np.array([[0.7, 0.0, 0.35], np.full(3, np.nan) if k == 1 else [0.7, 0.0, 0.39]])
        truth = np.array([[0.7, 0.0, 0.35], [0.7, 0.0, 0.39]])
        rec.record_camera(k * 0.04, rgb, pixels, boxes, found, truth)
    rec.close()
    rows = _temporal_rows(path)
    for entity in ("/camera/image", "/camera/image/detections", "/world/markers"):
        assert rows[entity] == 3, rows
    assert len(RrdReader(path).blueprints()) == 2  # the camera's layout replaces the first
    _, labels = _column(path, "/camera/image/detections", "Boxes2D:labels")
    assert labels == [["marker1", "marker2"], ["marker1"], ["marker1", "marker2"]]
