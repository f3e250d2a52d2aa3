"""Assembly: from a scenario and a method to the parts of one run.

Every part is built from its own section of the scenario (the sections are the parts' parameter
classes), so the translation is a handful of lines: the cell from ``robot``, ``surface``, ``tool``,
``sensor``, ``control``; the DMP from ``dmp`` and the demonstration; the force law from
``gains.<method>``; the coaching laws from ``coaching.mode`` and ``gains``; the tutor from
``coaching``; the person's tempo from ``tempo``; with ``coaching.perception = "camera"`` (gesture
coaching) the cell gets the fixed camera and the run a :class:`~wiping.perception.Perception` that
sees the markers.

The DMP starts at the nominal Ω = 2π / ``task.period_s``, the only period the robot is told; the
demonstration runs at ``tempo.demo_period_s`` when that is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from wiping.adaptation.base import AdaptationLaw
from wiping.adaptation.diff import Diff
from wiping.adaptation.direct import Direct
from wiping.adaptation.normal import estimate_delay
from wiping.adaptation.tilt import TiltLearning
from wiping.adaptation.velocity_resolved import VelocityResolved
from wiping.cell import CellConfig, WipingCell
from wiping.cell.patch import ContactPatch
from wiping.coaching.force import ForceCoaching
from wiping.coaching.gesture import GestureCoaching
from wiping.config.scenario import Scenario
from wiping.dmp import PeriodicDMP
from wiping.perception import FrameObserver, Perception
from wiping.person.demonstration import Demonstration
from wiping.person.patterns import PatternDemonstration
from wiping.person.tempo import PersonTempo
from wiping.person.tutor import MarkerHold, Tutor
from wiping.runner.surface_frame import TILT_DOFS, FaceModel, SurfaceFrame
from wiping.scene.builder import TCP_SITE, SceneParams
from wiping.scene.face import ELEMENT_RADIUS_M, face_layout
from wiping.scene.payload import tool_com_in_ft_frame, tool_inertia_in_ft_frame, tool_mass
from wiping.scene.surface import surface_height
from wiping.scene.tool import ToolParams

CONTACT_PENETRATION_M = 0.00057
"""Steady penetration of the pad into the table with the default ``solimp`` dmin = 0.05: 0.57 mm at
6 N on the box (0.50 mm at 3.1 N, 0.60 mm at 7.1 N; 0.51 mm at 6 N with dmin = 0.1)."""
Z_DOF = 2
"""The DMP DOF along the surface normal, adapted by the force law (x = 0, y = 1, z = 2)."""
X_DOF = 0
"""The DMP DOF along the stroke, coached by the tutor."""
Y_DOF = 1
"""The DMP DOF across the stroke (in the table's plane), coached by force too (pushes along y)."""
COACHED_AXES: dict[int, tuple[float, float, float]] = {
    X_DOF: (1.0, 0.0, 0.0),
    Y_DOF: (0.0, 1.0, 0.0),
}
"""Force coaching's DOFs and the world axis each one reads the tutor's force along."""


def cell_config(scenario: Scenario) -> CellConfig:
    """The cell of a scenario: robot, table, tool, sensor and controller settings."""
    return CellConfig(
        scene=SceneParams(
            robot=scenario.robot,
            surface=scenario.surface,
            tool=scenario.tool,
            markers=scenario.coaching.mode == "gesture",
            camera=scenario.coaching.camera if scenario.coaching.uses_camera else None,
        ),
        sensor=scenario.sensor,
        control=scenario.control,
        safety_limit_n=scenario.force.safety_limit_n,
        seed=scenario.seed,
    )


def start_height(scenario: Scenario, surface_z: float) -> float:
    """Tool-tip target height at the start: above the surface, or pressing with about F0.

    In contact the target lies below the surface by F0 (1/k + 1/K_z) (the pad, k its
    :attr:`~wiping.scene.tool.ToolParams.normal_stiffness_n_per_m`, and the impedance's z spring
    in series) plus the pad's steady contact penetration.
    """
    task = scenario.task
    if task.start == "above":
        return surface_z + task.start_height_m
    k, kz = scenario.tool.normal_stiffness_n_per_m, scenario.control.stiffness_n_per_m[2]
    depth = scenario.force.reference(0.0) * (1.0 / k + 1.0 / kz)
    return surface_z - depth - CONTACT_PENETRATION_M


def make_demonstration(scenario: Scenario) -> Demonstration:
    """The demonstrated stroke of a scenario (or its 2-D pattern, ``task.pattern``), centred on
    the surface's work point, at the person's period (``tempo.demo_period_s``, by default
    ``task.period_s``)."""
    task, surface = scenario.task, scenario.surface
    given = scenario.tempo.demo_period_s
    period = task.period_s if given is None else given
    if task.pattern != "line":  # a 2-D pattern (wiping.person.patterns)
        return PatternDemonstration(
            period_s=period,
            stroke_m=task.stroke_m,
            center=(surface.work_x_m, surface.work_y_m),
            seed=scenario.seed,
            kind=task.pattern,
            width_m=task.width_m,
            ratio=task.ratio,
        )
    return Demonstration(
        period_s=period,
        stroke_m=task.stroke_m,
        center=(surface.work_x_m, surface.work_y_m),
        variability=task.variability,
        seed=scenario.seed,
    )


def make_dmp(scenario: Scenario, demo: Demonstration, goal: np.ndarray, dt: float) -> PeriodicDMP:
    """The (x, y, z) DMP at ``goal`` — (x, y, z, r_x, r_y) when ``goal`` has five entries (the
    tilt DOFs of an estimated normal) — ready for the demonstration stage.

    With ``task.demo = "batch"`` x and y are fitted to ``task.demo_periods`` periods of the
    demonstration (sampled at ``dt``, by ``task.demo_fit``'s regression), z and the tilt to
    constants at their goals, and every DOF repeats; with ``"online"`` x and y are in learning
    mode (the runner feeds the demonstration). The phase source is ``dmp.phase_source``'s, at
    the nominal Ω = 2π / ``task.period_s``.
    """
    task = scenario.task
    n = goal.size
    omega = 2.0 * math.pi / task.period_s
    dmp = PeriodicDMP(scenario.dmp, goal=goal, omega=omega, y0=goal.copy())
    if task.demo == "batch":
        periods = max(task.demo_periods, 1)
        t_fit = np.arange(periods * round(task.period_s / dt)) * dt
        pos, _, _ = demo.sample(t_fit)
        pos[:, Z_DOF] = goal[Z_DOF]
        if n > 3:
            pos = np.hstack([pos, np.tile(goal[3:], (pos.shape[0], 1))])
        dmp.fit_batch(t_fit, pos, n_periods=periods, method=task.demo_fit)
        dmp.set_mode(range(n), "repeat")
    else:
        dmp.set_mode([0, 1], "learn")
        dmp.set_mode(range(Z_DOF, n), "repeat")
    return dmp


def make_force_law(scenario: Scenario, method: str) -> AdaptationLaw:
    """The law of ``method`` on the normal DOF, with the scenario's gains."""
    g = scenario.gains
    if method == "velocity_resolved":
        return VelocityResolved(g.velocity_resolved, dof=Z_DOF)
    if method == "direct":
        return Direct(g.direct, dof=Z_DOF)
    if method == "diff":
        return Diff(g.diff, dof=Z_DOF)
    raise ValueError(method)  # unreachable: Scenario validates methods


def make_coaching_law(scenario: Scenario) -> AdaptationLaw | None:
    """The coaching law on the stroke DOF, or ``None`` (the first of :func:`make_coaching_laws`)."""
    laws = make_coaching_laws(scenario)
    return laws[0] if laws else None


def make_coaching_laws(scenario: Scenario) -> list[AdaptationLaw]:
    """The coaching laws: force coaching on x and on y (each from the force along its own world
    axis, eq. (18)), or gesture coaching on x (eq. 19); none without coaching."""
    mode, g = scenario.coaching.mode, scenario.gains
    if mode == "force":
        return [
            ForceCoaching(g.force_coaching, dof=dof, axis=axis)
            for dof, axis in COACHED_AXES.items()
        ]
    if mode == "gesture":
        return [GestureCoaching(g.gesture, dof=X_DOF)]
    return []


def make_tilt_laws(scenario: Scenario) -> list[AdaptationLaw]:
    """The laws of the tilt DOFs (eq. (24)) when the normal is estimated, else none."""
    o = scenario.orientation
    if not o.estimated:
        return []
    lead = estimate_delay(o, scenario.sensor.equivalent_cutoff_hz()) if o.lag_compensation else 0.0
    return [TiltLearning(o, k, dof, lead) for k, dof in enumerate(TILT_DOFS)]


def make_tutor(scenario: Scenario, surface_z: float) -> Tutor:
    """The simulated tutor of a scenario (marker heights relative to the surface if asked).

    The pointing hand (``coaching.marker``) exists only with ``coaching.mode = "gesture"``, the
    one scene with markers; in the other modes the section is ignored (so that a gesture scenario
    can be run with ``--set coaching.mode=none`` for comparison).
    """
    c = scenario.coaching
    hold = None
    if c.marker is not None and c.mode == "gesture":
        m = c.marker
        pos = np.array(m.position, dtype=float)
        if m.relative_to_surface:
            pos[2] += surface_z
        hold = MarkerHold(
            (float(pos[0]), float(pos[1]), float(pos[2])),
            m.first_period,
            m.last_period,
            up=m.up,
            spacing_m=m.spacing_m,
        )
    return Tutor(pushes=tuple(c.pushes), markers=hold)


@dataclass
class Parts:
    """The assembled parts of one run (see :func:`assemble`).

    Attributes:
        scenario: the scenario.
        method: the force law's name.
        cell: the simulated cell.
        demo: the demonstrated stroke.
        dmp: the 3-DOF DMP, ready for the demonstration stage.
        laws: the force law on the normal DOF, then the coaching laws if any (x, then y).
        tutor: the simulated person.
        surface_z: the table height under the work point, m.
        omega: the nominal stroke frequency Ω = 2π / ``task.period_s``, rad/s (the DMP's Ω
            throughout with a constant phase; the oscillator's first guess with ``"afo"``).
        ticks_per_period: task ticks per nominal stroke period.
        demo_ticks: nominal task ticks of the online demonstration (0 for a batch fit); the
            stages count periods by the DMP's phase wraps, which with a constant Ω are exactly
            these numbers of ticks.
        person: the person's tempo (the demonstration's period, a lead).
        perception: the camera and tracker that gesture coaching sees the markers through
            (``coaching.perception = "camera"``), or ``None`` (the tutor's positions).
        tilt_laws: the laws of the tilt DOFs (an estimated normal), else empty.
        frame: the surface frame (eq. (25c) or (25), the normal estimate) when the normal is
            estimated, else ``None`` (the DMP's x, y, z are the target).
        patch: the flat pad's contact patch, read every recorded tick (``tool.pad = "flat"``),
            else ``None``.
    """

    scenario: Scenario
    method: str
    cell: WipingCell
    demo: Demonstration
    dmp: PeriodicDMP
    laws: list[AdaptationLaw]
    tutor: Tutor
    surface_z: float
    omega: float
    ticks_per_period: int
    demo_ticks: int
    person: PersonTempo
    perception: Perception | None = field(default=None)
    tilt_laws: list[AdaptationLaw] = field(default_factory=list)
    frame: SurfaceFrame | None = None
    patch: ContactPatch | None = None

    @property
    def n_ticks(self) -> int:
        """Nominal task ticks of the recorded stages, demonstration and adaptation (exact with a
        constant Ω)."""
        return self.demo_ticks + self.scenario.task.periods * self.ticks_per_period


def face_of(tool: ToolParams, model: mujoco.MjModel) -> FaceModel | None:
    """The flat pad's :class:`FaceModel` for :class:`SurfaceFrame` (the face centre's distance
    from the sensor at zero compression, its tilt stiffness with the elements in series with the
    mount, its edges, the payload's inertia about the sensor) of the tool ``tool`` in ``model``,
    ``None`` for the sphere."""
    if tool.pad != "flat":
        return None
    layout = face_layout(tool.face_shape)
    return FaceModel(
        lever_m=float(model.site(TCP_SITE).pos[2]),
        tilt_stiffness=layout.tilt_stiffness(
            tool.face_tilt_stiffness_nm_per_rad, tool.face_element_stiffness_n_per_m
        ),
        edges_m=layout.edges_m,
        inertia=tool_inertia_in_ft_frame(model),
    )


def make_perception(
    scenario: Scenario, cell: WipingCell, on_frame: FrameObserver | None = None
) -> Perception | None:
    """The camera pipeline of a gesture scenario with ``coaching.perception = "camera"``."""
    c = scenario.coaching
    if not c.uses_camera:
        return None
    return Perception(cell.model, c.camera, c.tracker, on_frame=on_frame)


def assemble(
    scenario: Scenario,
    method: str,
    on_frame: FrameObserver | None = None,
    *,
    visual: bool = True,
) -> Parts:
    """Build the cell, demonstration, DMP, laws, tutor (and camera) of one run of ``scenario``;
    ``on_frame`` is called with every camera frame. ``visual=False``: the cell's model without
    the geoms that only show (:class:`~wiping.cell.WipingCell`; the same physics), unless the
    scenario's camera renders them."""
    task = scenario.task
    visual = visual or scenario.coaching.uses_camera
    cell = WipingCell(cell_config(scenario), visual=visual)
    dt = cell.task_dt
    surface = scenario.surface
    h0 = float(surface_height(surface, surface.work_x_m, surface.work_y_m))
    demo = make_demonstration(scenario)
    goal = np.array([surface.work_x_m, surface.work_y_m, start_height(scenario, h0)])
    frame = None
    if scenario.orientation.estimated:
        goal = np.concatenate([goal, np.zeros(len(TILT_DOFS))])
        o, r = scenario.orientation, scenario.tool.pad_radius_m
        com = float(tool_com_in_ft_frame(cell.model)[2] - cell.model.site(TCP_SITE).pos[2])
        f_s = scenario.sensor.equivalent_cutoff_hz()
        m, k = tool_mass(cell.model), scenario.tool.normal_stiffness_n_per_m
        face = face_of(scenario.tool, cell.model)
        r = r if face is None else ELEMENT_RADIUS_M
        frame = SurfaceFrame(o, h0, cell.ik.home_quat, r, dt, m, com, f_s, k, face)
    dmp = make_dmp(scenario, demo, goal, dt)
    laws = [make_force_law(scenario, method), *make_coaching_laws(scenario)]
    ticks_per_period = round(task.period_s / dt)
    return Parts(
        scenario=scenario,
        method=method,
        cell=cell,
        demo=demo,
        dmp=dmp,
        laws=laws,
        tutor=make_tutor(scenario, h0),
        surface_z=h0,
        omega=2.0 * math.pi / task.period_s,
        ticks_per_period=ticks_per_period,
        demo_ticks=task.demo_periods * ticks_per_period if task.demo == "online" else 0,
        person=PersonTempo(scenario.tempo, demo),
        perception=make_perception(scenario, cell, on_frame),
        tilt_laws=make_tilt_laws(scenario),
        frame=frame,
        patch=ContactPatch(cell.model, cell.data) if scenario.tool.pad == "flat" else None,
    )
