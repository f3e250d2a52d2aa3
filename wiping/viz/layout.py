"""What a Rerun recording of a run holds and how it opens: its entity paths, the static scene
logged once, and the blueprint (the layout a viewer opens it with). Entity paths::

    world                         ViewCoordinates RIGHT_HAND_Z_UP (static)
    world/bodies/<body>           Transform3D of the body in the world: static for bodies welded
                                  to the world, one row per display frame for moving bodies
    world/bodies/<body>/<geom>    static Transform3D of the geom in its body and its shape
                                  (see :mod:`wiping.viz.geometry`)
    world/contact_force           Arrows3D: the contact force at the tool tip, per display frame
    world/dmp_path/<name>         LineStrips3D: a DMP target path (the tap logs one per period,
                                  ``period_<k>``, at the period's last time)
    plots/force/measured          Scalars (series ``force_measured``)
    plots/force/reference         Scalars (``force_reference``)
    plots/force/true              Scalars (``force_true``)
    plots/error                   Scalars (``error``: the adaptation law's error signal)
    plots/tool_height             Scalars (``tool_height``)
    plots/tutor_force             Scalars (``tutor_force``)
    camera/image                  Image: the cell camera's frame (gesture coaching with
                                  ``coaching.perception = "camera"``), at the camera's rate
    camera/image/detections       Boxes2D: the detected markers' pixel boxes, labelled, per frame
    world/markers                 Points3D: the marker centres detected in the frame (coloured)
                                  and the true ones (white, smaller), per camera frame
    plots/omega/estimate          Scalars (``omega_estimate``: the DMP's Ω, the oscillator's Ω̂)
    plots/omega/true              Scalars (``omega_true``: the person's frequency)

and, for a run with an estimated surface normal
(:meth:`~wiping.viz.recorder.RerunRecorder.record_normals`)::

    world/normals/tool_axis       Arrows3D: the tool axis (reversed, so that it points out of the
                                  table like the normals) at the tool tip, per display frame
    world/normals/estimated       Arrows3D: the estimated normal n̂, per display frame
    world/normals/true            Arrows3D: the table's true normal under the pad, per frame
    plots/normal_force            Scalars (``normal_force``: the true force along the normal)
    plots/normal_angle/tool_axis  Scalars (``tool_axis_error``: tool axis to normal, deg)
    plots/normal_angle/estimate   Scalars (``normal_estimate_error``: n̂ to normal, deg)

and, for a run with a dirt layer (area wiping,
:meth:`~wiping.viz.recorder.RerunRecorder.record_dirt`)::

    world/dirt                    Points3D: one point per dirt cell just above the table (static),
                                  its colour per display frame (brown: untouched, light: clean),
                                  all frames in one ``send_columns``

and, for a run with the flat pad (``tool.pad = "flat"``,
:meth:`~wiping.viz.recorder.RerunRecorder.record_patch`)::

    world/patch                   Points3D: the face's elements in contact, coloured by their
                                  normal force (yellow: little, red: the run's most), per display
                                  frame, all frames in one ``send_columns``

Time is the duration timeline ``sim_time`` (simulated seconds); log time is not recorded, so the
same run gives the same ``.rrd``. The blueprint puts the 3-D view of ``world`` beside a column of
five plots (force, error, tool height, tutor force, Ω).

The static scene (:func:`log_static_scene`): the world's view coordinates, the poses of the bodies
welded to the world, every drawn geom (:mod:`wiping.viz.geometry`), the series' legend names and
colours, the arrows' colours, and the first blueprint.
"""

from __future__ import annotations

from collections.abc import Iterable

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from wiping.viz.geometry import WORLD, GeomEntity, body_path, wxyz_to_xyzw

TIMELINE = "sim_time"
CONTACT_FORCE = "world/contact_force"
DMP_PATH = "world/dmp_path"
PLOT_FORCE = "plots/force"
FORCE_MEASURED = "plots/force/measured"
FORCE_REFERENCE = "plots/force/reference"
FORCE_TRUE = "plots/force/true"
ERROR = "plots/error"
TOOL_HEIGHT = "plots/tool_height"
TUTOR_FORCE = "plots/tutor_force"
CAMERA_IMAGE = "camera/image"
CAMERA_DETECTIONS = "camera/image/detections"
MARKERS = "world/markers"
MARKER_COLORS = ((230, 40, 40), (40, 90, 230))
"""Drawing colours of ``marker1`` and ``marker2``."""
PLOT_OMEGA = "plots/omega"
OMEGA_ESTIMATE = "plots/omega/estimate"
OMEGA_TRUE = "plots/omega/true"
NORMAL_TOOL_AXIS = "world/normals/tool_axis"
NORMAL_ESTIMATED = "world/normals/estimated"
NORMAL_TRUE = "world/normals/true"
NORMAL_FORCE = "plots/normal_force"
PLOT_NORMAL_ANGLE = "plots/normal_angle"
TOOL_AXIS_ERROR = "plots/normal_angle/tool_axis"
NORMAL_ESTIMATE_ERROR = "plots/normal_angle/estimate"
DIRT = "world/dirt"
"""The dirt layer on the table (area wiping, :mod:`wiping.scene.dirt`): one coloured point per
cell, its colour per display frame."""
PATCH = "world/patch"
"""The flat pad's elements in contact (``tool.pad = "flat"``): one point per element bearing,
coloured by its normal force, per display frame."""
PATCH_LOW_RGB = np.array([255.0, 230.0, 80.0])
PATCH_HIGH_RGB = np.array([200.0, 20.0, 20.0])
"""The colours of an element bearing almost nothing and of the run's most loaded one."""
DIRT_CLEAN_RGB = np.array([235.0, 235.0, 225.0])
DIRT_DIRTY_RGB = np.array([120.0, 80.0, 40.0])
"""The colours of a clean and of an untouched cell (linear in the dirt between them)."""

#: Series name (keyword of :meth:`~wiping.viz.recorder.RerunRecorder.record_series`) -> entity
#: path.
SERIES: dict[str, str] = {
    "force_measured": FORCE_MEASURED,
    "force_reference": FORCE_REFERENCE,
    "force_true": FORCE_TRUE,
    "error": ERROR,
    "tool_height": TOOL_HEIGHT,
    "tutor_force": TUTOR_FORCE,
    "omega_estimate": OMEGA_ESTIMATE,
    "omega_true": OMEGA_TRUE,
    "normal_force": NORMAL_FORCE,
    "tool_axis_error": TOOL_AXIS_ERROR,
    "normal_estimate_error": NORMAL_ESTIMATE_ERROR,
}

# Legend name and colour of each series.
_SERIES_STYLE: dict[str, tuple[str, tuple[int, int, int]]] = {
    FORCE_MEASURED: ("measured", (31, 119, 180)),
    FORCE_REFERENCE: ("reference", (214, 39, 40)),
    FORCE_TRUE: ("true", (44, 160, 44)),
    ERROR: ("error signal", (148, 103, 189)),
    TOOL_HEIGHT: ("tool height", (255, 127, 14)),
    TUTOR_FORCE: ("tutor force", (140, 86, 75)),
    OMEGA_ESTIMATE: ("DMP's Ω̂", (31, 119, 180)),
    OMEGA_TRUE: ("person's Ω", (60, 60, 60)),
    NORMAL_FORCE: ("normal force", (44, 160, 44)),
    TOOL_AXIS_ERROR: ("tool axis", (255, 127, 14)),
    NORMAL_ESTIMATE_ERROR: ("estimate", (31, 119, 180)),
}

#: Entity path -> colour of the normal arrows.
_NORMAL_ARROWS: dict[str, tuple[int, int, int]] = {
    NORMAL_TOOL_AXIS: (255, 127, 14),
    NORMAL_ESTIMATED: (31, 119, 180),
    NORMAL_TRUE: (40, 40, 40),
}


def blueprint(normals: bool = False, camera: bool = False) -> rrb.Blueprint:
    """The layout a recording opens with.

    Args:
        normals: add the plots of surface-normal following (normal force, angles).
        camera: add the camera's image (with the detections) at the top of the plot column.

    Returns:
        The 3-D view of ``world`` (3/5 of the width) beside a column of plots: force (measured,
        reference, true), error signal, tool height, tutor force, Ω (the DMP's and the
        person's), and with ``normals`` the normal force and the tool-axis and estimate errors.
    """
    plots: list[rrb.View] = [
        rrb.TimeSeriesView(origin=PLOT_FORCE, name="Force [N]"),
        rrb.TimeSeriesView(origin=ERROR, name="Error signal"),
        rrb.TimeSeriesView(origin=TOOL_HEIGHT, name="Tool height [m]"),
        rrb.TimeSeriesView(origin=TUTOR_FORCE, name="Tutor force [N]"),
        rrb.TimeSeriesView(origin=PLOT_OMEGA, name="Ω [rad/s]"),
    ]
    if normals:
        plots += [
            rrb.TimeSeriesView(origin=NORMAL_FORCE, name="Normal force [N]"),
            rrb.TimeSeriesView(origin=PLOT_NORMAL_ANGLE, name="Angle to the normal [deg]"),
        ]
    if camera:
        plots.insert(0, rrb.Spatial2DView(origin=CAMERA_IMAGE, name="Camera"))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin=WORLD, name="Scene"),
            rrb.Vertical(*plots),
            column_shares=[3, 2],
        ),
    )


def log_static_scene(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    geoms: list[GeomEntity],
    moving: Iterable[int],
) -> None:
    """Log the static scene of a recording (module docstring) into ``rec``.

    Args:
        rec: the recording.
        model: the model drawn.
        geoms: its drawn geoms (:func:`~wiping.viz.geometry.model_geometry`).
        moving: the bodies whose poses are logged per display frame (the others of ``geoms``
            get their pose once, here).
    """
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for b in sorted({ge.body for ge in geoms} - set(moving)):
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
    for path, color in _NORMAL_ARROWS.items():
        rec.log(path, rr.Arrows3D.from_fields(colors=[color], radii=[0.0025]), static=True)
    rec.send_blueprint(blueprint())
