"""The scenario schema: what a scenario TOML file may say, with defaults and valid ranges.

A scenario is one experiment of the paper: a cell (robot, table, tool, sensor,
controller), a task (period, stroke, number of periods, how it starts), a force
reference, DMP settings, the gains of each law, a tutor, and the list of methods to
run (each method is one run of the same cell). Every field validates itself; the
TOML loader (:mod:`wiping.config_io`) reports errors with the field's dotted path.

Units are SI and appear in the field names (``_m``, ``_s``, ``_n``, ``_hz``, ``_deg``).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from wiping._validation import (
    check_choice,
    check_int,
    check_nonnegative,
    check_positive,
    check_range,
    check_task_rate,
)
from wiping.errors import ConfigError
from wiping.scene.robots import robot_names
from wiping.tutor import Push

SCENARIO_DIR = Path(
    os.environ.get("WIPING_SCENARIOS", Path(__file__).resolve().parents[1] / "scenarios")
)
"""Where bundled scenarios live: the repository's ``scenarios/`` (or ``$WIPING_SCENARIOS``)."""


def bundled_scenarios() -> dict[str, Path]:
    """Name → path of every bundled scenario TOML."""
    if not SCENARIO_DIR.is_dir():
        return {}
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml"))}


def resolve_scenario(name_or_path: str | os.PathLike[str]) -> Path:
    """A bundled scenario name or a TOML path; an unknown name lists the available ones."""
    arg = str(name_or_path)
    bundled = bundled_scenarios()
    if arg in bundled:
        return bundled[arg]
    p = Path(arg)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise ConfigError(f"scenario file not found: {p}")
        return p
    names = ", ".join(bundled) or "(none found)"
    raise ConfigError(f"unknown scenario {arg!r}; available: {names}")


METHODS = ("velocity_resolved", "direct", "diff")
"""Force-adaptation laws on the z DOF (see :mod:`wiping.adaptation`)."""


@dataclass(frozen=True)
class TaskSection:
    """The wiping task. Adaptation periods are counted from 1 after the demonstration."""

    period_s: float = 2.0
    stroke_m: float = 0.12
    periods: int = 20
    demo_periods: int = 3
    demo: Literal["online", "batch"] = "batch"
    start: Literal["contact", "above"] = "contact"
    start_height_m: float = 0.03
    center_x_m: float = 0.55
    variability: float = 0.0

    def __post_init__(self) -> None:
        check_range("period_s", self.period_s, 0.2, 20.0)
        check_range("stroke_m", self.stroke_m, 0.0, 0.2, lo_open=True)
        check_int("periods", self.periods, 1, 10000)
        check_int("demo_periods", self.demo_periods, 0, 100)
        check_choice("demo", self.demo, ("online", "batch"))
        check_choice("start", self.start, ("contact", "above"))
        check_range("start_height_m", self.start_height_m, 0.0, 0.2)
        check_range("center_x_m", self.center_x_m, 0.35, 0.75)
        check_range("variability", self.variability, 0.0, 0.2)
        if self.demo == "online" and self.demo_periods < 1:
            raise ConfigError("demo_periods must be >= 1 when demo = 'online', got 0")


@dataclass(frozen=True)
class ForceSection:
    """Desired contact force F0(φ) = target_n (+ amplitude_n · sin φ when sinusoidal)."""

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
class SurfaceSection:
    """Table top: flat, tilted about the world y axis, or sinusoidal along x."""

    kind: Literal["flat", "tilted", "sinusoidal"] = "flat"
    tilt_deg: float = 0.0
    amplitude_m: float = 0.005
    wavelength_m: float = 0.16

    def __post_init__(self) -> None:
        check_choice("kind", self.kind, ("flat", "tilted", "sinusoidal"))
        check_range("tilt_deg", self.tilt_deg, 0.0, 45.0, hi_open=True)
        check_range("amplitude_m", self.amplitude_m, 0.0, 0.05)
        check_range("wavelength_m", self.wavelength_m, 0.0, 2.0, lo_open=True)


@dataclass(frozen=True)
class ToolSection:
    """The compliant sponge (slide joint) and the pad."""

    k_env_n_per_m: float = 3000.0
    damping_n_s_per_m: float = 30.0
    friction: float = 0.3

    def __post_init__(self) -> None:
        check_range("k_env_n_per_m", self.k_env_n_per_m, 0.0, 1e5, lo_open=True)
        check_nonnegative("damping_n_s_per_m", self.damping_n_s_per_m)
        check_range("friction", self.friction, 0.0, 2.0)


@dataclass(frozen=True)
class SensorSection:
    """F/T sensor noise, bias and low-pass filter."""

    noise_std_n: float = 0.2
    bias_n: float = 0.0
    filter_hz: float = 20.0

    def __post_init__(self) -> None:
        check_range("noise_std_n", self.noise_std_n, 0.0, 10.0)
        check_range("bias_n", self.bias_n, -10.0, 10.0)
        check_range("filter_hz", self.filter_hz, 0.0, 500.0, lo_open=True)


@dataclass(frozen=True)
class ControlSection:
    """Rates and Cartesian impedance gains."""

    physics_hz: float = 1000.0
    task_hz: float = 250.0
    stiffness_n_per_m: tuple[float, float, float] = (1000.0, 1000.0, 2000.0)
    rot_stiffness_nm_per_rad: float = 100.0
    damping_ratio: float = 1.0

    def __post_init__(self) -> None:
        check_range("physics_hz", self.physics_hz, 0.0, 10000.0, lo_open=True)
        check_range("task_hz", self.task_hz, 0.0, self.physics_hz, lo_open=True)
        check_task_rate(self.task_hz, self.physics_hz)
        for k in self.stiffness_n_per_m:
            check_range("stiffness_n_per_m", k, 0.0, 20000.0)
        check_range("rot_stiffness_nm_per_rad", self.rot_stiffness_nm_per_rad, 0.0, 2000.0)
        check_range("damping_ratio", self.damping_ratio, 0.0, 5.0)


@dataclass(frozen=True)
class DMPSection:
    """Periodic DMP settings, eqs. (1)–(9)."""

    n_kernels: int = 25
    alpha_z: float = 8.0
    beta_z: float = 2.0
    forgetting: float = 0.9995
    p_min: float = 0.05
    p_max: float = 1.0

    def __post_init__(self) -> None:
        check_int("n_kernels", self.n_kernels, 2, 500)
        check_positive("alpha_z", self.alpha_z)
        check_positive("beta_z", self.beta_z)
        check_range("forgetting", self.forgetting, 0.0, 1.0, lo_open=True)
        check_positive("p_min", self.p_min)
        check_range("p_max", self.p_max, self.p_min, 1e6)


@dataclass(frozen=True)
class VelocityResolvedGains:
    kp: float = 0.02
    kd: float = 0.0

    def __post_init__(self) -> None:
        check_range("kp", self.kp, 0.0, 1.0)
        check_range("kd", self.kd, 0.0, 1.0)


@dataclass(frozen=True)
class DirectGains:
    kl: float = 0.004
    kfb: float = 0.0

    def __post_init__(self) -> None:
        check_range("kl", self.kl, 0.0, 1.0)
        check_range("kfb", self.kfb, 0.0, 10.0)


@dataclass(frozen=True)
class DiffGains:
    kl: float = 0.0362
    filter_hz: float = 8.0

    def __post_init__(self) -> None:
        check_range("kl", self.kl, 0.0, 1.0)
        check_range("filter_hz", self.filter_hz, 0.0, 100.0, lo_open=True)


@dataclass(frozen=True)
class ForceCoachingGains:
    kF: float = 0.06
    dead_zone_n: float = 4.0

    def __post_init__(self) -> None:
        check_range("kF", self.kF, 0.0, 10.0)
        check_range("dead_zone_n", self.dead_zone_n, 0.0, 50.0)


@dataclass(frozen=True)
class GestureGains:
    gain: float = 10.0
    p_min: float = 0.01

    def __post_init__(self) -> None:
        check_range("gain", self.gain, 0.0, 1e4, lo_open=True)
        check_range("p_min", self.p_min, 0.0, 0.1, lo_open=True, hi_open=True)


@dataclass(frozen=True)
class GainsSection:
    """One gain set per law, for every scenario.

    The force-law defaults are the *fair gains* of ``wiping sweep`` (half of each law's
    largest gain without error growth over 60 periods on the 5° tilt; see
    :mod:`wiping.sweep` and the README): kp = 0.02, kl(Direct) = 0.004, kl(Diff) = 0.0362.
    """

    velocity_resolved: VelocityResolvedGains = field(default_factory=VelocityResolvedGains)
    direct: DirectGains = field(default_factory=DirectGains)
    diff: DiffGains = field(default_factory=DiffGains)
    force_coaching: ForceCoachingGains = field(default_factory=ForceCoachingGains)
    gesture: GestureGains = field(default_factory=GestureGains)


@dataclass(frozen=True)
class MarkerSection:
    """A pointing hand held near the path (see :class:`wiping.tutor.MarkerHold`)."""

    position: tuple[float, float, float] = (0.72, 0.0, 0.0)
    relative_to_surface: bool = True
    first_period: int = 2
    last_period: int = 6
    up: bool = False
    spacing_m: float = 0.02

    def __post_init__(self) -> None:
        check_int("first_period", self.first_period, 1)
        check_int("last_period", self.last_period, self.first_period)
        check_range("spacing_m", self.spacing_m, 0.0, 0.1, lo_open=True)


@dataclass(frozen=True)
class CoachingSection:
    """Coaching of the x DOF: by force (the tutor's pushes, :class:`wiping.tutor.Push`) or by
    gesture (a hand held near the path, :class:`MarkerSection`)."""

    mode: Literal["none", "force", "gesture"] = "none"
    pushes: list[Push] = field(default_factory=list)
    marker: MarkerSection | None = None

    def __post_init__(self) -> None:
        check_choice("mode", self.mode, ("none", "force", "gesture"))
        if self.mode == "gesture" and self.marker is None:
            raise ConfigError("marker must be given when mode = 'gesture'")


@dataclass(frozen=True)
class Scenario:
    """A complete experiment: one cell, one task, several methods (one run each)."""

    name: str = "custom"
    description: str = ""
    robot: str = "iiwa14"
    seed: int = 0
    methods: list[str] = field(default_factory=lambda: ["velocity_resolved"])
    task: TaskSection = field(default_factory=TaskSection)
    force: ForceSection = field(default_factory=ForceSection)
    surface: SurfaceSection = field(default_factory=SurfaceSection)
    tool: ToolSection = field(default_factory=ToolSection)
    sensor: SensorSection = field(default_factory=SensorSection)
    control: ControlSection = field(default_factory=ControlSection)
    dmp: DMPSection = field(default_factory=DMPSection)
    gains: GainsSection = field(default_factory=GainsSection)
    coaching: CoachingSection = field(default_factory=CoachingSection)

    def __post_init__(self) -> None:
        check_choice("robot", self.robot, robot_names())
        check_int("seed", self.seed, 0)
        if not self.methods:
            raise ConfigError("methods must list at least one of " + ", ".join(METHODS))
        for m in self.methods:
            check_choice("methods", m, METHODS)
        if len(set(self.methods)) != len(self.methods):
            raise ConfigError(f"methods must not repeat a method, got {self.methods}")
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
