"""Rerun recording of a MuJoCo run: static geometry, per-body poses, force arrow, DMP path, plots.

Entity paths (module constants; every recorder uses exactly these)::

    world                         ViewCoordinates RIGHT_HAND_Z_UP (static)
    world/bodies/<body>           Transform3D of the body in the world (xpos, xquat) per display
                                  frame; static for bodies welded to the world
    world/bodies/<body>/<geom>    static Transform3D of the geom in its body + its shape
                                  (Boxes3D, Capsules3D, Cylinders3D, Ellipsoids3D, Mesh3D)
    world/contact_force           Arrows3D: the contact force at the tool tip, per display frame
    world/dmp_path/<name>         LineStrips3D: a DMP target path (e.g. one per period)
    world/markers/<name>          Points3D: an occasional marker (e.g. a gesture target)
    plots/force/measured          Scalars  (record_scalars key ``force_measured``)
    plots/force/reference         Scalars  (``force_reference``)
    plots/force/true              Scalars  (``force_true``)
    plots/error                   Scalars  (``error``: the adaptation error signal)
    plots/tool_height             Scalars  (``tool_height``)
    plots/tutor_force             Scalars  (``tutor_force``)
    plots/extra/<key>             Scalars  (any other record_scalars keyword; not in the blueprint)

Time is the duration timeline ``sim_time`` (simulated seconds).

Cost model. ``rr.log`` costs ~90 µs a call, far too much for a 1 kHz loop. The recorder therefore
(1) takes body poses and the force arrow only at a display rate (30 Hz by default): a call between
two display ticks returns after one float comparison; (2) copies what it takes into preallocated
NumPy buffers; (3) sends full buffers as columns with ``send_columns`` (one call per entity per
buffer, not per sample). Scalars are kept at every call (or at ``scalar_rate_hz``): the call
appends its time and keyword dict to two lists, regrouped into one column per series at flush;
a loop that steps in blocks passes whole arrays with ``record_scalar_block`` instead.
Measured here (12-body scene, process CPU incl. Rerun's threads), per set of calls
``record_frame`` + ``record_scalars`` (six series) + ``record_force_arrow``: the recorder's own
work ~3 µs (poses ~0.2, arrow ~0.4, series ~2.5 incl. their encoding), ~1.3 µs with
``scalar_rate_hz=250``; the caller's argument evaluation and the calls add ~2 µs. Called at the
250 Hz task rate in the real closed loop it cost ~10 % of a 60 s run; ``python -m
wiping.viz.bench`` measures it against stand-in loops. The .rrd grows ~2.7 MB (250 Hz calls) to
~8 MB (1 kHz calls) per simulated minute.

Each recorder owns its own :class:`rerun.RecordingStream`; the global stream is never used, so two
recorders in one process write to separate recordings.
"""

from __future__ import annotations

import itertools
import math
import os
import re
import sys
import uuid
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from wiping._validation import check_choice, check_int, check_positive
from wiping.errors import ConfigError, ModelError, WipingError

# ---------------------------------------------------------------------------------------------
# Entity paths and timeline
# ---------------------------------------------------------------------------------------------

TIMELINE = "sim_time"
WORLD = "world"
BODIES = "world/bodies"
CONTACT_FORCE = "world/contact_force"
DMP_PATH = "world/dmp_path"
MARKERS = "world/markers"
PLOTS = "plots"
PLOT_FORCE = "plots/force"
FORCE_MEASURED = "plots/force/measured"
FORCE_REFERENCE = "plots/force/reference"
FORCE_TRUE = "plots/force/true"
ERROR = "plots/error"
TOOL_HEIGHT = "plots/tool_height"
TUTOR_FORCE = "plots/tutor_force"
PLOT_EXTRA = "plots/extra"

#: ``record_scalars`` keyword -> entity path.
SERIES: dict[str, str] = {
    "force_measured": FORCE_MEASURED,
    "force_reference": FORCE_REFERENCE,
    "force_true": FORCE_TRUE,
    "error": ERROR,
    "tool_height": TOOL_HEIGHT,
    "tutor_force": TUTOR_FORCE,
}

# Legend name and colour of each known series.
_SERIES_STYLE: dict[str, tuple[str, tuple[int, int, int]]] = {
    FORCE_MEASURED: ("measured", (31, 119, 180)),
    FORCE_REFERENCE: ("reference", (214, 39, 40)),
    FORCE_TRUE: ("true", (44, 160, 44)),
    ERROR: ("error signal", (148, 103, 189)),
    TOOL_HEIGHT: ("tool height", (255, 127, 14)),
    TUTOR_FORCE: ("tutor force", (140, 86, 75)),
}

MODES = ("save", "spawn", "serve", "memory")

#: Half extent used for an infinite MuJoCo plane (size 0), and the thickness of the plane's box.
PLANE_INFINITE_HALF = 2.0
PLANE_HALF_THICKNESS = 5e-4

_NAME_RE = re.compile(r"[^A-Za-z0-9_.\-]")


def entity_name(name: str, fallback: str) -> str:
    """A MuJoCo name as one entity-path part: characters outside ``[A-Za-z0-9_.-]`` become ``_``;
    an empty name becomes ``fallback`` (e.g. ``"body3"``)."""
    return _NAME_RE.sub("_", name) if name else fallback


def body_path(model: mujoco.MjModel, body_id: int) -> str:
    """``world/bodies/<body name>`` (``world`` for body 0, ``body<id>`` for an unnamed body)."""
    return f"{BODIES}/{entity_name(model.body(body_id).name, f'body{body_id}')}"


# ---------------------------------------------------------------------------------------------
# Static geometry
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GeomEntity:
    """One geom as Rerun data: ``shape`` is drawn at ``path`` in the geom frame, which
    ``transform`` places in the frame of body ``body`` (MuJoCo ``geom_pos``, ``geom_quat``)."""

    path: str
    body: int
    geom: int
    transform: rr.Transform3D
    shape: Any


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """MuJoCo quaternion order (w, x, y, z) -> Rerun order (x, y, z, w), along the last axis."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def geom_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """The colour MuJoCo draws a geom with: its material's rgba if it has a material and its own
    rgba is the default (0.5, 0.5, 0.5, 1), else its own rgba."""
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
    return np.divide(vn, norm, out=np.zeros_like(vn), where=norm > 0)


def hfield_mesh(model: mujoco.MjModel, hfield_id: int) -> tuple[np.ndarray, np.ndarray]:
    """Top surface of a height field as (vertices (nrow*ncol, 3), triangles (2(nrow-1)(ncol-1), 3)).

    MuJoCo's convention: ``hfield_size = (sx, sy, sz, base)``, elevation data normalised to [0, 1],
    row ``r`` at ``y = -sy + 2 sy r/(nrow-1)``, column ``c`` at ``x = -sx + 2 sx c/(ncol-1)``,
    height ``z = sz * data[r, c]`` in the geom frame. Triangles wind counter-clockwise seen from +z.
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
    """Every drawable geom of ``model`` whose ``geom_group`` is in ``groups``, as a
    :class:`GeomEntity` at ``world/bodies/<body>/<geom>`` (``geom<id>`` when unnamed).

    Collision-only geoms (MuJoCo convention: group 3) are skipped by default; so are geoms with
    alpha 0 and types Rerun has no shape for (SDF). Boxes -> Boxes3D, spheres and ellipsoids ->
    Ellipsoids3D, capsules -> Capsules3D (shifted by -half-length along z), cylinders ->
    Cylinders3D, planes -> a 1 mm thick box (2 m half extent when infinite), height fields and
    meshes -> Mesh3D; colour from :func:`geom_rgba`.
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
    """Ids of the bodies whose pose can change: a joint on the path to the world (``body_weldid``
    not 0) or a mocap body on that path."""
    ids = []
    for b in range(1, model.nbody):
        k, moves = b, int(model.body_weldid[b]) != 0
        while not moves and k > 0:
            moves = int(model.body_mocapid[k]) >= 0
            k = int(model.body_parentid[k])
        if moves:
            ids.append(b)
    return np.asarray(ids, dtype=np.intp)


# ---------------------------------------------------------------------------------------------
# Recorder
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RerunParams:
    """Options of :class:`RerunRecorder`.

    mode: ``save`` (write ``path``, an ``.rrd``), ``spawn`` (start a native viewer; needs a
    display), ``serve`` (gRPC server + web viewer, non-blocking; see :attr:`RerunRecorder.url`),
    ``memory`` (in-process :attr:`RerunRecorder.memory`), or None (disabled: every call returns at
    once).
    rate_hz: display rate of body poses and the force arrow. scalar_rate_hz: rate of the plotted
    series (None: every call). force_scale: arrow length per newton [m/N]. buffer_frames,
    buffer_samples: buffer sizes (display frames, scalar samples) before an automatic flush.
    """

    mode: str | None = None
    path: str | None = None
    rate_hz: float = 30.0
    scalar_rate_hz: float | None = None
    force_scale: float = 0.01
    groups: tuple[int, ...] = (0, 1, 2)
    buffer_frames: int = 256
    buffer_samples: int = 4096
    grpc_port: int = 9876
    web_port: int = 9090

    def __post_init__(self) -> None:
        if self.mode is not None:
            check_choice("mode", self.mode, MODES)
        if self.mode == "save" and (self.path is None or not str(self.path).endswith(".rrd")):
            raise ConfigError(f"path must be a file name ending in .rrd, got {self.path!r}")
        check_positive("rate_hz", self.rate_hz)
        if self.scalar_rate_hz is not None:
            check_positive("scalar_rate_hz", self.scalar_rate_hz)
        check_positive("force_scale", self.force_scale)
        check_int("buffer_frames", self.buffer_frames, 1)
        check_int("buffer_samples", self.buffer_samples, 1)
        check_int("grpc_port", self.grpc_port, 1, 65535)
        check_int("web_port", self.web_port, 1, 65535)


class _Ticker:
    """Decides whether time ``t`` starts a new tick of a grid ``k / rate``: the first call at or
    after each grid time is due; calls before the next grid time are not."""

    __slots__ = ("next_t", "rate")

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.next_t = -math.inf

    def due(self, t: float) -> bool:
        if t < self.next_t:
            return False
        self.next_t = (math.floor(t * self.rate + 1e-9) + 1.0) / self.rate - 1e-9
        return True


@dataclass
class _Counts:
    """What has been recorded so far (for reports and tests)."""

    frames: int = 0
    arrows: int = 0
    samples: dict[str, int] = field(default_factory=dict)


class RerunRecorder:
    """Records a MuJoCo run to Rerun at a display rate, in batches.

    Usage::

        rec = RerunRecorder(model, "wiping", mode="save", path="out/run.rrd")
        rec.log_static()                           # geometry + blueprint
        for each physics step:
            rec.record_frame(data.time, data)      # cheap between display ticks
            rec.record_scalars(data.time, force_measured=f, force_reference=f0, error=e)
            rec.record_force_arrow(data.time, tip_pos, force_vec)
        rec.record_path("period_3", dmp_points)    # (N, 3) world points
        rec.close()

    The model passed here fixes which bodies get poses (the moving ones with drawn geometry).
    Keyword options are the fields of :class:`RerunParams` (validated there), plus
    ``recording_id`` (default: a fresh UUID) and ``serve_url``: in mode ``serve``, join that
    running server (another recorder's :attr:`url`) instead of starting one -- a process can host
    one web viewer, so the second run of a scenario passes the first run's ``url``. In ``serve``
    mode the data stay available while the process lives: a CLI should wait (e.g. for Ctrl-C)
    after the runs.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        application_id: str = "wiping",
        mode: str | None = None,
        rate_hz: float = 30.0,
        *,
        path: str | os.PathLike[str] | None = None,
        recording_id: str | None = None,
        scalar_rate_hz: float | None = None,
        force_scale: float = 0.01,
        groups: Sequence[int] = (0, 1, 2),
        buffer_frames: int = 256,
        buffer_samples: int = 4096,
        grpc_port: int = 9876,
        web_port: int = 9090,
        serve_url: str | None = None,
    ) -> None:
        self.params = RerunParams(
            mode=mode,
            path=None if path is None else str(path),
            rate_hz=rate_hz,
            scalar_rate_hz=scalar_rate_hz,
            force_scale=force_scale,
            groups=tuple(int(g) for g in groups),
            buffer_frames=buffer_frames,
            buffer_samples=buffer_samples,
            grpc_port=grpc_port,
            web_port=web_port,
        )
        self.model = model
        self.enabled = mode is not None
        self.url: str | None = serve_url
        self.memory: Any = None
        self.counts = _Counts()
        self._closed = False
        p = self.params
        geoms = model_geometry(model, p.groups) if self.enabled else []
        with_geom = {ge.body for ge in geoms}
        self._bodies = np.asarray(
            [b for b in moving_bodies(model) if b in with_geom], dtype=np.intp
        )
        self._body_paths = [body_path(model, int(b)) for b in self._bodies]
        nb = len(self._bodies)
        self._frame_ticker = _Ticker(p.rate_hz)
        self._arrow_ticker = _Ticker(p.rate_hz)
        self._frame_t = np.zeros(p.buffer_frames)
        self._pos = np.zeros((p.buffer_frames, nb, 3))
        self._quat = np.zeros((p.buffer_frames, nb, 4))
        self._nframe = 0
        self._arrow_t = np.zeros(p.buffer_frames)
        self._arrow_o = np.zeros((p.buffer_frames, 3))
        self._arrow_v = np.zeros((p.buffer_frames, 3))
        self._narrow = 0
        self._scalar_t: list[float] = []
        self._scalar_rows: list[dict[str, float]] = []
        self._blocks: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
        self._block_rows = 0
        self._scalar_ticker = _Ticker(p.scalar_rate_hz) if p.scalar_rate_hz is not None else None
        self._scalar_accepted = -math.inf
        self._last_t = 0.0
        self.rec: rr.RecordingStream | None = None
        if self.enabled:
            self.rec = rr.RecordingStream(
                application_id, recording_id=recording_id or str(uuid.uuid4())
            )
            self.rec.set_log_time_enabled(False)
            self._connect()

    # -- sinks -----------------------------------------------------------------------------------

    def _connect(self) -> None:
        assert self.rec is not None
        p = self.params
        if p.mode == "save":
            assert p.path is not None
            Path(p.path).parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(p.path)
        elif p.mode == "spawn":
            if sys.platform.startswith("linux") and not (
                os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
            ):
                raise WipingError(
                    "rerun mode 'spawn' needs a display (no DISPLAY/WAYLAND_DISPLAY); "
                    "use mode 'save' or 'serve'"
                )
            self.rec.spawn(port=p.grpc_port)
        elif p.mode == "serve" and self.url is not None:
            # join the server another recorder of this process started (one web viewer, one
            # recording per run)
            self.rec.connect_grpc(self.url)
        elif p.mode == "serve":
            try:
                self.url = self.rec.serve_grpc(grpc_port=p.grpc_port)
                rr.serve_web_viewer(web_port=p.web_port, open_browser=False, connect_to=self.url)
            except RuntimeError as exc:
                raise WipingError(
                    f"rerun mode 'serve': cannot start the viewer server ({exc}); in one process "
                    "start one server and pass its url as serve_url to the other recorders"
                ) from exc
        elif p.mode == "memory":
            self.memory = self.rec.memory_recording()

    # -- static data -----------------------------------------------------------------------------

    def blueprint(self) -> rrb.Blueprint:
        """The 3-D view of ``world`` beside a column of plots: force (measured, reference, true),
        error signal, tool height, tutor force."""
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin=WORLD, name="Scene"),
                rrb.Vertical(
                    rrb.TimeSeriesView(origin=PLOT_FORCE, name="Force [N]"),
                    rrb.TimeSeriesView(origin=ERROR, name="Error signal"),
                    rrb.TimeSeriesView(origin=TOOL_HEIGHT, name="Tool height [m]"),
                    rrb.TimeSeriesView(origin=TUTOR_FORCE, name="Tutor force [N]"),
                ),
                column_shares=[3, 2],
            ),
        )

    def log_static(self, model: mujoco.MjModel | None = None) -> None:
        """Log the geometry of ``model`` (default: the constructor's), the fixed bodies' poses,
        the series styles and the blueprint, all static."""
        if self.rec is None:
            return
        model = self.model if model is None else model
        if model.nbody != self.model.nbody or model.ngeom != self.model.ngeom:
            raise ModelError("log_static: model differs from the recorder's model")
        rec = self.rec
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        moving = set(self._bodies.tolist())
        geoms = model_geometry(model, self.params.groups)
        for b in sorted({ge.body for ge in geoms} - moving):
            rec.log(
                body_path(model, b),
                rr.Transform3D(
                    translation=np.array(data.xpos[b]),
                    quaternion=rr.Quaternion(xyzw=wxyz_to_xyzw(data.xquat[b])),
                ),
                static=True,
            )
        for ge in geoms:
            rec.log(ge.path, ge.transform, static=True)
            rec.log(ge.path, ge.shape, static=True)
        for path, (name, color) in _SERIES_STYLE.items():
            rec.log(path, rr.SeriesLines(names=[name], colors=[color]), static=True)
        rec.log(
            CONTACT_FORCE,
            rr.Arrows3D.from_fields(colors=[(230, 30, 30)], radii=[0.004]),
            static=True,
        )
        rec.send_blueprint(self.blueprint())

    # -- hot path --------------------------------------------------------------------------------

    def record_frame(self, t: float, data: mujoco.MjData) -> bool:
        """Buffer the world poses (``xpos``, ``xquat``) of the moving bodies if ``t`` starts a new
        display frame; returns whether it did. Between display ticks this is one comparison."""
        if t < self._frame_ticker.next_t or not self._frame_ticker.due(t) or self.rec is None:
            return False
        i = self._nframe
        self._frame_t[i] = t
        np.take(data.xpos, self._bodies, axis=0, out=self._pos[i])
        np.take(data.xquat, self._bodies, axis=0, out=self._quat[i])
        self._nframe = i + 1
        self._last_t = t
        self.counts.frames += 1
        if self._nframe == self.params.buffer_frames:
            self._flush_frames()
        return True

    def record_force_arrow(
        self, t: float, origin: Sequence[float], vector: Sequence[float]
    ) -> bool:
        """Buffer the contact-force arrow (``origin`` [m], force ``vector`` [N], drawn
        ``force_scale`` m per N) if ``t`` starts a new display frame; returns whether it did."""
        if t < self._arrow_ticker.next_t or not self._arrow_ticker.due(t) or self.rec is None:
            return False
        i = self._narrow
        self._arrow_t[i] = t
        self._arrow_o[i] = origin
        np.multiply(vector, self.params.force_scale, out=self._arrow_v[i])
        self._narrow = i + 1
        self.counts.arrows += 1
        if self._narrow == self.params.buffer_frames:
            self._flush_arrows()
        return True

    def record_scalars(self, t: float, **values: float) -> None:
        """Buffer one sample of each named series (keys of :data:`SERIES`; any other key goes to
        ``plots/extra/<key>``). Every call is kept unless ``scalar_rate_hz`` is set (then the calls
        of the first time stamp at or after each tick are kept).

        The hot path only appends ``t`` and the keyword dict itself to two lists (~0.1 µs beyond
        the call); values are read (``float``) when the buffer is flushed, so pass numbers, not
        arrays that will be overwritten.
        """
        if self.rec is None:
            return
        ticker = self._scalar_ticker
        if ticker is not None and t != self._scalar_accepted:
            if t < ticker.next_t or not ticker.due(t):
                return
            self._scalar_accepted = t
        self._scalar_t.append(t)
        self._scalar_rows.append(values)
        if len(self._scalar_t) >= self.params.buffer_samples:
            self._flush_scalars()

    def record_scalar_block(self, t: np.ndarray, **columns: np.ndarray) -> None:
        """Buffer many samples at once: ``t`` (n,) times and, per series, an (n,) array of values
        (same keys as :meth:`record_scalars`). For a loop that steps the physics in blocks: one
        call per block instead of one per step. The arrays are copied; ``scalar_rate_hz`` does not
        apply (the caller chose the resolution)."""
        tt = np.array(t, dtype=float).reshape(-1)
        checked = {}
        for key, col in columns.items():
            arr = np.array(col, dtype=float).reshape(-1)
            if arr.shape != tt.shape:
                raise ConfigError(f"{key} must have {tt.size} values like t, got {arr.size}")
            checked[key] = arr
        if self.rec is None or tt.size == 0:
            return
        for key, arr in checked.items():
            self._blocks.setdefault(key, []).append((tt, arr))
        self._block_rows += tt.size
        if self._block_rows >= self.params.buffer_samples:
            self._flush_blocks()

    def _flush_blocks(self) -> None:
        for key, parts in self._blocks.items():
            if parts:
                t = np.concatenate([q[0] for q in parts])
                v = np.concatenate([q[1] for q in parts])
                self._send_series(key, t, v)
                parts.clear()
        self._block_rows = 0

    # -- occasional data -------------------------------------------------------------------------

    def _points(self, name: str, points: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
        arr = np.asarray(points, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != 3 or not np.all(np.isfinite(arr)):
            raise ConfigError(f"{name} must be a finite (N, 3) array, got shape {arr.shape}")
        return arr

    def record_path(
        self,
        name: str,
        points: Sequence[Sequence[float]] | np.ndarray,
        t: float | None = None,
        color: tuple[int, int, int] = (0, 160, 255),
    ) -> None:
        """Log a DMP target path (``points``: (N, 3) world positions, N >= 2) as a line strip at
        ``world/dmp_path/<name>``, at time ``t`` (default: the last recorded frame's time)."""
        arr = self._points("points", points)
        if arr.shape[0] < 2:
            raise ConfigError(f"points must have at least 2 rows, got {arr.shape[0]}")
        if self.rec is None:
            return
        self.rec.set_time(TIMELINE, duration=self._last_t if t is None else t)
        self.rec.log(
            f"{DMP_PATH}/{entity_name(name, 'path')}",
            rr.LineStrips3D([arr], colors=[color], radii=[0.002]),
        )

    def record_marker(
        self,
        t: float,
        name: str,
        position: Sequence[float],
        radius: float = 0.01,
        color: tuple[int, int, int] = (255, 200, 0),
    ) -> None:
        """Log a point marker at ``world/markers/<name>`` (one ``rr.log``: for occasional events;
        moving markers should be mocap bodies, which :meth:`record_frame` records)."""
        arr = self._points("position", [position])
        if self.rec is None:
            return
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log(
            f"{MARKERS}/{entity_name(name, 'marker')}",
            rr.Points3D(arr, radii=[radius], colors=[color]),
        )

    # -- flushing --------------------------------------------------------------------------------

    def _flush_frames(self) -> None:
        n = self._nframe
        if n == 0 or self.rec is None:
            return
        times = [rr.TimeColumn(TIMELINE, duration=self._frame_t[:n].copy())]
        quat = self._quat[:n][..., [1, 2, 3, 0]]
        for j, path in enumerate(self._body_paths):
            self.rec.send_columns(
                path,
                indexes=times,
                columns=rr.Transform3D.columns(
                    translation=self._pos[:n, j].copy(), quaternion=quat[:, j].copy()
                ),
            )
        self._nframe = 0

    def _flush_arrows(self) -> None:
        n = self._narrow
        if n == 0 or self.rec is None:
            return
        self.rec.send_columns(
            CONTACT_FORCE,
            indexes=[rr.TimeColumn(TIMELINE, duration=self._arrow_t[:n].copy())],
            columns=rr.Arrows3D.columns(
                origins=self._arrow_o[:n].copy(), vectors=self._arrow_v[:n].copy()
            ),
        )
        self._narrow = 0

    def _flush_scalars(self) -> None:
        """Regroup the buffered rows into one (time, value) column per key and send each."""
        rows, times = self._scalar_rows, self._scalar_t
        if not rows or self.rec is None:
            return
        t_all = np.asarray(times, dtype=float)
        keys0 = rows[0].keys()
        if all(row.keys() == keys0 for row in rows):
            # Common case: every call named the same series (one pass, no regrouping).
            k = len(keys0)
            flat = itertools.chain.from_iterable(row.values() for row in rows)
            vals = np.fromiter(flat, dtype=float, count=k * len(rows)).reshape(-1, k)
            for j, key in enumerate(keys0):
                self._send_series(key, t_all, vals[:, j])
        else:
            index: dict[str, list[int]] = {}
            value: dict[str, list[float]] = {}
            for i, row in enumerate(rows):
                for key, v in row.items():
                    index.setdefault(key, []).append(i)
                    value.setdefault(key, []).append(v)
            for key, idx in index.items():
                self._send_series(key, t_all[idx], np.asarray(value[key], dtype=float))
        rows.clear()
        times.clear()

    def _send_series(self, key: str, t: np.ndarray, v: np.ndarray) -> None:
        assert self.rec is not None
        path = SERIES.get(key, f"{PLOT_EXTRA}/{entity_name(key, 'series')}")
        self.rec.send_columns(
            path,
            indexes=[rr.TimeColumn(TIMELINE, duration=t)],
            columns=rr.Scalars.columns(scalars=np.ascontiguousarray(v)),
        )
        self.counts.samples[key] = self.counts.samples.get(key, 0) + len(v)

    def flush(self) -> None:
        """Send every buffered column (poses, arrows, series) to the sink."""
        self._flush_frames()
        self._flush_arrows()
        self._flush_scalars()
        self._flush_blocks()

    def close(self) -> None:
        """Flush and finish the recording (``save``: the file is complete afterwards). In ``serve``
        mode the server keeps the data for viewers while the process lives. Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self.rec is None:
            return
        self.flush()
        self.rec.flush(timeout_sec=10.0)
        if self.params.mode == "save":
            self.rec.disconnect()

    def __enter__(self) -> RerunRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
