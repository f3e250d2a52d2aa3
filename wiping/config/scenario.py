"""The scenario schema: what a scenario TOML file may say, with defaults and valid ranges.

A scenario is one experiment of the paper: a cell (robot, table, tool, sensor,
controller), a task (period, stroke, number of periods, how it starts), a force
reference, DMP settings, the gains of each law, a tutor, surface-normal following
(``orientation``), and the list of methods to run (each method is one run of the same cell; with
``orientation.compare`` two, :func:`scenario_runs`). The sections are the parts' own parameter
classes, so there is one schema; every field validates itself, and :class:`Scenario` checks
what couples sections. The TOML loader (:mod:`wiping.config.io`) reports errors with the
field's dotted path.

Units are SI and appear in the field names (``_m``, ``_s``, ``_n``, ``_hz``, ``_deg``).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Literal

from wiping.adaptation.diff import DiffGains
from wiping.adaptation.direct import DirectGains
from wiping.adaptation.normal import OrientationParams, estimate_delay
from wiping.adaptation.tilt import MAX_LEAD_S
from wiping.adaptation.velocity_resolved import VelocityResolvedGains
from wiping.cell import ControlParams
from wiping.coaching.force import ForceCoachingGains
from wiping.coaching.gesture import GestureGains
from wiping.control.sensor import SensorParams, check_filter_rate
from wiping.dmp.params import DMPParams, euler_step_limit
from wiping.errors import ConfigError
from wiping.perception.tracker import TrackerParams
from wiping.person.patterns import MAX_RATIO, PATTERNS
from wiping.person.tempo import TempoParams
from wiping.person.tutor import Push
from wiping.scene.camera import CameraParams
from wiping.scene.dirt import CoverageParams
from wiping.scene.robots import robot_names
from wiping.scene.surface import MAX_SLOPE_DEG, SurfaceParams, max_curvature
from wiping.scene.tool import ToolParams
from wiping.util.validation import check_choice, check_int, check_range, check_vector

NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")
"""A scenario name: one safe path component (it is the default output folder ``out/<name>``)."""

METHODS = ("velocity_resolved", "direct", "diff")
"""Force-adaptation laws on the DOF along the surface normal (see :mod:`wiping.adaptation`)."""

PATTERN_REACH_X_M = (0.25, 0.85)
"""World x range a 2-D pattern must stay in, m (the work points' range, ``surface.work_x_m`` in
[0.35, 0.75], widened by 0.1 m)."""
PATTERN_REACH_Y_M = 0.25
"""Largest |y| of a 2-D pattern, m."""

FIXED_SUFFIX = "_fixed"
"""Name suffix of the run without orientation following that ``orientation.compare`` adds."""


@dataclass(frozen=True)
class TaskSection:
    """The wiping task. Adaptation periods are counted from 1 after the demonstration.

    The stroke is centred on the surface's work point (``surface.work_x_m``, ``work_y_m``).

    Attributes:
        period_s: stroke period T, s, in [0.2, 20], a whole number of task steps.
        stroke_m: half stroke (amplitude along x), m, in (0, 0.2].
        periods: adaptation periods, in [1, 10000].
        demo_periods: demonstration periods, in [0, 100] (at least 1 for ``demo = "online"``).
        demo: ``"batch"`` (the DMP is fitted to the demonstration before the run) or
            ``"online"`` (the robot follows the demonstration while the DMP learns it).
        demo_fit: the batch fit's regression (``demo = "batch"``): ``"lwr"`` (locally weighted
            regression, the default: the fixed point of the paper's RLS, eqs. (6)–(9), whose
            smoothing bias shrinks the stroke's limit cycle by 2.8 %, 0.233 of 0.24 m) or
            ``"ls"`` (global least squares of eq. (3): the DMP plays the stroke it was shown; the
            curved tables' scenarios, held to the demonstrated stroke, use it).
        start: ``"contact"`` (start pressing with about F0) or ``"above"`` (start
            ``start_height_m`` above the surface).
        start_height_m: m, in [0, 0.2].
        variability: relative slow amplitude variation of the demonstration, in [0, 0.2].
        pattern: the demonstrated path (:mod:`wiping.person.patterns`): ``"line"`` (the left–right
            stroke of :mod:`wiping.person.demonstration`), ``"ellipse"``, ``"figure8"`` or
            ``"lissajous"``; the 2-D patterns span ± ``stroke_m`` along x and ± ``width_m``
            along y.
        width_m: half extent of a 2-D pattern across the stroke (along y), m, in (0, 0.2].
        ratio: the Lissajous frequency ratio a:b (x turns a times, y b times a period), two
            coprime integers in [1, 20].
    """

    period_s: float = 2.0
    stroke_m: float = 0.12
    periods: int = 20
    demo_periods: int = 3
    demo: Literal["online", "batch"] = "batch"
    demo_fit: Literal["lwr", "ls"] = "lwr"
    start: Literal["contact", "above"] = "contact"
    start_height_m: float = 0.03
    variability: float = 0.0
    pattern: Literal["line", "ellipse", "figure8", "lissajous"] = "line"
    width_m: float = 0.05
    ratio: tuple[int, int] = (5, 3)

    def __post_init__(self) -> None:
        check_range("period_s", self.period_s, 0.2, 20.0)
        check_range("stroke_m", self.stroke_m, 0.0, 0.2, lo_open=True)
        check_int("periods", self.periods, 1, 10000)
        check_int("demo_periods", self.demo_periods, 0, 100)
        check_choice("demo", self.demo, ("online", "batch"))
        check_choice("demo_fit", self.demo_fit, ("lwr", "ls"))
        check_choice("start", self.start, ("contact", "above"))
        check_range("start_height_m", self.start_height_m, 0.0, 0.2)
        check_range("variability", self.variability, 0.0, 0.2)
        if self.demo == "online" and self.demo_periods < 1:
            raise ConfigError("demo_periods must be >= 1 when demo = 'online', got 0")
        check_choice("pattern", self.pattern, PATTERNS)
        check_range("width_m", self.width_m, 0.0, 0.2, lo_open=True)
        ratio = list(self.ratio) if isinstance(self.ratio, (tuple, list)) else [self.ratio]
        whole = [isinstance(r, int) and not isinstance(r, bool) for r in ratio]
        if len(ratio) != 2 or not all(whole) or not all(1 <= r <= MAX_RATIO for r in ratio):
            raise ConfigError(
                f"ratio must be two integers in [1, {MAX_RATIO}] (a:b, the x and y turns of a "
                f"period), got {ratio}"
            )
        if math.gcd(*ratio) != 1:
            raise ConfigError(
                f"ratio must be two coprime integers (a common factor repeats a shorter path), "
                f"got {ratio}"
            )


@dataclass(frozen=True)
class ForceSection:
    """Desired contact force F0(φ) = target_n (+ amplitude_n · sin φ when sinusoidal).

    Attributes:
        target_n: F0, N, in (0, 50].
        profile: ``"constant"`` or ``"sinusoidal"``.
        amplitude_n: amplitude of the sinusoidal profile, N, in [0, 20], below target_n.
        safety_limit_n: a run stops (``diverged``) when the measured contact force exceeds this,
            N, in [10, 1000].
    """

    target_n: float = 6.0
    profile: Literal["constant", "sinusoidal"] = "constant"
    amplitude_n: float = 2.0
    safety_limit_n: float = 100.0

    def __post_init__(self) -> None:
        check_range("target_n", self.target_n, 0.0, 50.0, lo_open=True)
        check_choice("profile", self.profile, ("constant", "sinusoidal"))
        check_range("amplitude_n", self.amplitude_n, 0.0, 20.0)
        check_range("safety_limit_n", self.safety_limit_n, 10.0, 1000.0)
        if self.profile == "sinusoidal" and self.amplitude_n >= self.target_n:
            raise ConfigError(
                f"amplitude_n must be < target_n ({self.target_n:g}) for a sinusoidal "
                f"profile, got {self.amplitude_n:g}"
            )

    def reference(self, phase: float) -> float:
        """F0(φ) in N."""
        if self.profile == "sinusoidal":
            return self.target_n + self.amplitude_n * math.sin(phase)
        return self.target_n


@dataclass(frozen=True)
class GainsSection:
    """One gain set per law, for every scenario (each law's defaults live with the law).

    The force-law defaults are the *fair gains* of ``wiping sweep`` (half of each law's smallest
    critical gain — the largest without error growth over 60 periods — over the default
    envelope's hard conditions; see :mod:`wiping.envelope.sweep` and ``docs/method.md``). Direct's
    and
    Diff's ``kl`` are per period (m/(N·period)), the velocity-resolved ``kp`` in m/(N·s).
    """

    velocity_resolved: VelocityResolvedGains = field(default_factory=VelocityResolvedGains)
    direct: DirectGains = field(default_factory=DirectGains)
    diff: DiffGains = field(default_factory=DiffGains)
    force_coaching: ForceCoachingGains = field(default_factory=ForceCoachingGains)
    gesture: GestureGains = field(default_factory=GestureGains)


@dataclass(frozen=True)
class MarkerSection:
    """A pointing hand held near the path (see :class:`wiping.person.tutor.MarkerHold`).

    ``position`` (m, each coordinate in [-2, 2]; its z above the surface when
    ``relative_to_surface``), ``first_period`` <= ``last_period`` in [1, 10000], ``spacing_m``
    in (0, 0.1].
    """

    position: tuple[float, float, float] = (0.72, 0.0, 0.0)
    relative_to_surface: bool = True
    first_period: int = 2
    last_period: int = 6
    up: bool = False
    spacing_m: float = 0.04

    def __post_init__(self) -> None:
        for x in check_vector("position", self.position, 3):
            check_range("position", x, -2.0, 2.0)
        first = check_int("first_period", self.first_period, 1, 10000)
        last = check_int("last_period", self.last_period, 1, 10000)
        if last < first:
            raise ConfigError(f"last_period must be >= first_period ({first}), got {last}")
        check_range("spacing_m", self.spacing_m, 0.0, 0.1, lo_open=True)


@dataclass(frozen=True)
class CoachingSection:
    """Coaching of the path in the table's plane: by force (the tutor's pushes,
    :class:`wiping.person.tutor.Push`, reshape x and y) or by gesture (a hand held near the path,
    :class:`MarkerSection`, reshapes x).

    Attributes:
        mode: ``"none"``, ``"force"`` or ``"gesture"``.
        pushes: the tutor's pushes (``[[coaching.pushes]]``).
        marker: the pointing hand (gesture coaching).
        perception: how gesture coaching sees the markers: ``"camera"`` (the simulated camera
            and tracker, :mod:`wiping.perception`; needs offscreen OpenGL) or ``"oracle"`` (the
            tutor's scripted positions).
        camera: the fixed camera (:class:`~wiping.scene.camera.CameraParams`).
        tracker: the marker tracker (:class:`~wiping.perception.tracker.TrackerParams`).
    """

    mode: Literal["none", "force", "gesture"] = "none"
    pushes: list[Push] = field(default_factory=list)
    marker: MarkerSection | None = None
    perception: Literal["camera", "oracle"] = "camera"
    camera: CameraParams = field(default_factory=CameraParams)
    tracker: TrackerParams = field(default_factory=TrackerParams)

    def __post_init__(self) -> None:
        check_choice("mode", self.mode, ("none", "force", "gesture"))
        check_choice("perception", self.perception, ("camera", "oracle"))
        if self.mode == "gesture" and self.marker is None:
            raise ConfigError("marker must be given when mode = 'gesture'")

    @property
    def uses_camera(self) -> bool:
        """Gesture coaching from the camera (the only user of the camera)."""
        return self.mode == "gesture" and self.perception == "camera"


@dataclass(frozen=True)
class Scenario:
    """A complete experiment: one cell, one task, several methods (one run each).

    Each section is the parameter class of the part it configures (``surface``:
    :class:`~wiping.scene.surface.SurfaceParams`, ``tool``: :class:`~wiping.scene.tool.ToolParams`,
    ``sensor``: :class:`~wiping.control.sensor.SensorParams`, ``control``:
    :class:`~wiping.cell.ControlParams`, ``dmp``: :class:`~wiping.dmp.params.DMPParams`,
    ``gains.<law>``: the law's gains class, ``tempo``: :class:`~wiping.person.tempo.TempoParams`,
    ``orientation``: :class:`~wiping.adaptation.normal.OrientationParams`, ``coverage``: the
    dirt layer, :class:`~wiping.scene.dirt.CoverageParams`, absent by default), so every default and
    range is written once, there. ``name`` (:data:`NAME_RE`) is one path component, as it names
    the default output folder.
    What couples two sections is checked here, with the scenario keys in the message: a scenario
    that loads runs.
    """

    name: str = "custom"
    description: str = ""
    robot: str = "iiwa14"
    seed: int = 0
    methods: list[str] = field(default_factory=lambda: ["velocity_resolved"])
    task: TaskSection = field(default_factory=TaskSection)
    force: ForceSection = field(default_factory=ForceSection)
    surface: SurfaceParams = field(default_factory=SurfaceParams)
    tool: ToolParams = field(default_factory=ToolParams)
    sensor: SensorParams = field(default_factory=SensorParams)
    control: ControlParams = field(default_factory=ControlParams)
    dmp: DMPParams = field(default_factory=DMPParams)
    gains: GainsSection = field(default_factory=GainsSection)
    coaching: CoachingSection = field(default_factory=CoachingSection)
    tempo: TempoParams = field(default_factory=TempoParams)
    orientation: OrientationParams = field(default_factory=OrientationParams)
    coverage: CoverageParams | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and NAME_RE.fullmatch(self.name)):
            raise ConfigError(
                "name must be 1 to 100 letters, digits, '_', '.' or '-', starting with a letter or "
                f"a digit (it names the output folder), got {self.name!r}"
            )
        check_choice("robot", self.robot, robot_names())
        check_int("seed", self.seed, 0, 2**32 - 1)
        if not self.methods:
            raise ConfigError("methods must list at least one of " + ", ".join(METHODS))
        for m in self.methods:
            check_choice("methods", m, METHODS)
        if len(set(self.methods)) != len(self.methods):
            raise ConfigError(f"methods must not repeat a method, got {self.methods}")
        self._check_rates()
        check_filter_rate(self.sensor.filter_hz, self.control.physics_hz)
        self._check_dmp_step()
        if self.coaching.camera.rate_hz > self.control.task_hz:
            raise ConfigError(
                f"coaching.camera.rate_hz must be <= control.task_hz ({self.control.task_hz:g}), "
                f"got {self.coaching.camera.rate_hz:g}"
            )
        self._check_oscillator()
        self._check_tempo()
        self._check_surface_fits()
        self._check_orientation()
        self._check_pattern()
        if self.force.target_n >= self.force.safety_limit_n:
            raise ConfigError(
                f"force.target_n must be < force.safety_limit_n ({self.force.safety_limit_n:g}), "
                f"got {self.force.target_n:g}"
            )

    def _check_rates(self) -> None:
        task_dt = 1.0 / self.control.task_hz
        if self.task.period_s < 10 * task_dt:
            raise ConfigError(
                f"task.period_s must be at least 10 task steps (10 / control.task_hz = "
                f"{10 * task_dt:g} s), got {self.task.period_s:g}"
            )
        ticks = self.task.period_s * self.control.task_hz
        if abs(ticks - round(ticks)) > 1e-6 * ticks:
            raise ConfigError(
                f"task.period_s must be a whole number of task steps (1 / control.task_hz = "
                f"{task_dt:g} s), got {self.task.period_s:g}"
            )

    def _check_pattern(self) -> None:
        """A 2-D pattern must stay within the robot's reach (:data:`PATTERN_REACH_X_M`,
        :data:`PATTERN_REACH_Y_M`; on the table it stays, as ± 0.2 m plus the pad is inside the
        top's ± 0.25 m (a board; ± 0.30 m a height field) × ± 0.35 m); the dirt cells must not
        be larger than the pad."""
        task, surface = self.task, self.surface
        if task.pattern != "line":
            lo, hi = PATTERN_REACH_X_M
            x0, x1 = surface.work_x_m - task.stroke_m, surface.work_x_m + task.stroke_m
            if x0 < lo or x1 > hi:
                raise ConfigError(
                    f"task.stroke_m must keep the pattern within the robot's reach, "
                    f"surface.work_x_m ± task.stroke_m within [{lo:g}, {hi:g}] m, got "
                    f"[{x0:.4g}, {x1:.4g}]"
                )
            y = abs(surface.work_y_m) + task.width_m
            if y > PATTERN_REACH_Y_M:
                raise ConfigError(
                    f"task.width_m must keep the pattern within the robot's reach, "
                    f"|surface.work_y_m| + task.width_m <= {PATTERN_REACH_Y_M:g} m, got {y:.4g}"
                )
        if task.pattern == "lissajous" and task.ratio[0] != 1 and self.dmp.phase_source == "afo":
            raise ConfigError(
                f"dmp.phase_source must be 'constant' with task.pattern = 'lissajous' and "
                f"task.ratio = {list(task.ratio)} (the oscillator locks to the tool's x, which "
                f"turns {task.ratio[0]} times a period), got 'afo'"
            )
        cov, pad = self.coverage, self.tool.pad_radius_m
        if cov is not None and cov.cell_m > pad:
            raise ConfigError(
                f"coverage.cell_m must be in [0.001, {pad:g}] (at most tool.pad_radius_m), got "
                f"{cov.cell_m:g}"
            )

    def _check_orientation(self) -> None:
        """With the estimated normal's lag compensated, the delay it predicts over must stay
        within :data:`~wiping.adaptation.tilt.MAX_LEAD_S` (the filters' cut-offs set it)."""
        o = self.orientation
        if not (o.estimated and o.lag_compensation):
            return
        delay = estimate_delay(o, self.sensor.equivalent_cutoff_hz())
        if delay > MAX_LEAD_S:
            raise ConfigError(
                f"orientation.lag_compensation must be false when the normal estimate lags by "
                f"more than {MAX_LEAD_S:g} s (raise orientation.filter_hz, "
                f"orientation.reference_hz or sensor.filter_hz), got a lag of {delay:.3g} s"
            )

    def _check_surface_fits(self) -> None:
        """A curved top must keep its normal within 25° of vertical over the stroke (on a bowl,
        over a 2-D pattern's corners too) and be
        curved at most half as much as the pad (so the pad touches it at one point and keeps
        contact in its hollows)."""
        surface, pad = self.surface, self.tool.pad_radius_m
        if surface.kind in ("cylinder", "bowl"):
            reach, what = self.task.stroke_m, f"task.stroke_m = {self.task.stroke_m:g}"
            if surface.kind == "bowl" and self.task.pattern != "line":  # a 2-D pattern's corner
                reach = math.hypot(self.task.stroke_m, self.task.width_m)
                what += f", task.width_m = {self.task.width_m:g}"
            r_min = max(reach / math.sin(math.radians(MAX_SLOPE_DEG)), 2.0 * pad)
            if surface.radius_m < r_min:
                raise ConfigError(
                    f"surface.radius_m must be in [{r_min:.4g}, 2] for a {surface.kind} with "
                    f"{what} and tool.pad_radius_m = {pad:g} "
                    f"(the normal within {MAX_SLOPE_DEG:g}° of vertical over the stroke, the "
                    f"radius at least twice the pad's), got {surface.radius_m:g}"
                )
        if surface.kind == "sinusoidal" and max_curvature(surface) * 2.0 * pad > 1.0:
            k = 2.0 * math.pi / surface.wavelength_m
            a_max = 1.0 / (2.0 * pad * k * k)
            raise ConfigError(
                f"surface.amplitude_m must be in (0, {a_max:.4g}] for surface.wavelength_m = "
                f"{surface.wavelength_m:g} and tool.pad_radius_m = {pad:g} (the hollows' radius "
                f"of curvature 1 / (amplitude_m (2π / wavelength_m)²) at least twice the pad's, "
                f"so that the pad keeps contact), got {surface.amplitude_m:g}"
            )

    def _check_dmp_step(self) -> None:
        """The DMP's Euler step Ω·dt must be below its stability limit (eq. (1)–(2))."""
        if self.dmp.integrator != "euler":
            return
        tau = 2.0 * math.pi / self.task.period_s / self.control.task_hz
        limit = euler_step_limit(self.dmp)
        if not tau < limit:
            raise ConfigError(
                f"dmp.alpha_z, dmp.beta_z: the Euler step 2π / (task.period_s · control.task_hz) "
                f"= {tau:g} must be < {limit:g} (the stability limit for alpha_z = "
                f"{self.dmp.alpha_z:g}, beta_z = {self.dmp.beta:g}); lower them, raise "
                f"control.task_hz, or set dmp.integrator = 'exact'"
            )

    def _check_oscillator(self) -> None:
        """With ``dmp.phase_source = "afo"``: an online demonstration to lock to, Ω bounds that
        hold the nominal Ω and keep the DMP's Euler step stable, and an Euler step of the
        oscillator that does not overshoot at the task rate (``docs/method.md``, section 11)."""
        if self.dmp.phase_source != "afo":
            return
        if self.task.demo != "online":
            raise ConfigError(
                f"dmp.phase_source must be 'constant' with task.demo = {self.task.demo!r} (the "
                "oscillator locks to the demonstration as it is shown, task.demo = 'online'; a "
                "batch fit is given the period), got 'afo'"
            )
        afo, hz = self.dmp.afo, self.control.task_hz
        nominal = 2.0 * math.pi / self.task.period_s
        where = f"2π / task.period_s = {nominal:g} rad/s (the nominal Ω, the oscillator's guess)"
        if afo.omega_min > nominal:
            raise ConfigError(f"dmp.afo.omega_min must be <= {where}, got {afo.omega_min:g}")
        if afo.omega_max < nominal:
            raise ConfigError(f"dmp.afo.omega_max must be >= {where}, got {afo.omega_max:g}")
        if self.dmp.integrator == "euler":
            top = euler_step_limit(self.dmp) * hz
            if not afo.omega_max < top:
                raise ConfigError(
                    f"dmp.afo.omega_max must be < {top:g} rad/s (the Euler step limit of "
                    f"dmp.alpha_z, dmp.beta_z times control.task_hz; or set dmp.integrator = "
                    f"'exact'), got {afo.omega_max:g}"
                )
        regressors = afo.n_harmonics + 1
        eta_max = 2.0 * hz / regressors
        if not afo.learning_rate < eta_max:
            raise ConfigError(
                f"dmp.afo.learning_rate must be < 2 · control.task_hz / (dmp.afo.n_harmonics + 1)"
                f" = {eta_max:g} (above it the series' Euler step overshoots), got "
                f"{afo.learning_rate:g}"
            )
        k_max = 2.0 * hz - regressors * afo.learning_rate
        if not afo.coupling < k_max:
            raise ConfigError(
                f"dmp.afo.coupling must be < 2 · control.task_hz − (dmp.afo.n_harmonics + 1) · "
                f"dmp.afo.learning_rate = {k_max:g} (above it the oscillator's Euler step "
                f"overshoots and cannot converge at the task rate), got {afo.coupling:g}"
            )

    def _check_tempo(self) -> None:
        """The person's own demonstration period needs an online demonstration (a lead that
        reaches beyond ``task.periods`` is cut where the run ends, so that a short run of a
        scenario, ``--set task.periods=3``, still loads)."""
        if self.tempo.demo_period_s is not None and self.task.demo != "online":
            raise ConfigError(
                f"tempo.demo_period_s must be unset with task.demo = {self.task.demo!r} (a batch "
                "fit is cut into whole periods, so it is given the period; use task.demo = "
                f"'online'), got {self.tempo.demo_period_s:g}"
            )


def scenario_runs(scenario: Scenario) -> list[tuple[str, str, Scenario]]:
    """The runs of a scenario, in order: ``(run name, method, scenario of the run)``.

    One run per method, named by it; with ``orientation.compare`` each is followed by its twin
    without orientation following (``orientation.follow = false``), named
    ``<method>_fixed`` (:data:`FIXED_SUFFIX`).
    """
    out: list[tuple[str, str, Scenario]] = []
    fixed = None
    if scenario.orientation.compare:
        o = dataclasses.replace(scenario.orientation, follow=False, compare=False)
        fixed = dataclasses.replace(scenario, orientation=o)
    for method in scenario.methods:
        out.append((method, method, scenario))
        if fixed is not None:
            out.append((method + FIXED_SUFFIX, method, fixed))
    return out
