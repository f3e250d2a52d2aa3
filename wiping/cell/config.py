"""What defines a cell: the controller's rates, gains and IK (:class:`ControlParams`, a scenario's
``control`` section) and the whole cell (:class:`CellConfig`: scene, sensor, controller, safety
limit, seed). :class:`~wiping.cell.WipingCell` builds and steps it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from wiping.control.governor import GovernorParams
from wiping.control.ik import IKParams
from wiping.control.impedance import ImpedanceParams
from wiping.control.sensor import SensorParams, check_filter_rate
from wiping.errors import ConfigError
from wiping.scene import builder, tool
from wiping.scene.builder import SceneParams
from wiping.util.validation import (
    check_choice,
    check_finite,
    check_int,
    check_range,
    check_task_rate,
)

SETPOINT_MODES: tuple[str, ...] = ("interpolate", "hold")
TORQUE_LAWS: tuple[str, ...] = ("linearized", "exact")
FRAME_SITES: tuple[str, ...] = (tool.TOOL_TIP_SITE, builder.TCP_SITE)
"""Sites of the cell's tool the IK may position: the pad's lowest point, or the rigid tool tip."""
MAX_PHYSICS_HZ = 20000.0
MAX_JOINT_SPEED_GRACE_S = 0.1
"""The longest ``control.joint_speed_grace_s``, s."""
MIN_RATE_HZ = 0.5
"""Lowest physics and task rate, Hz: a period (at most 20 s) needs at least 10 task steps."""


@dataclass(frozen=True)
class ControlParams(ImpedanceParams):
    """The controller: rates, the Cartesian impedance's gains (inherited from
    :class:`~wiping.control.impedance.ImpedanceParams`) and the IK; also the ``control`` section
    of a scenario.

    Attributes:
        physics_hz: physics and impedance rate, Hz, in [0.5, 20000].
        task_hz: task (IK, DMP, laws) rate, Hz, in [0.5, physics_hz], with physics_hz / task_hz an
            integer.
        setpoint_mode: ``"interpolate"`` or ``"hold"`` (module docstring).
        dynamics_every: refresh ``Λ``, ``D`` and the nullspace projector every this many task
            ticks, in [1, 1000] (default 4: 62.5 Hz at the default rates; the configuration moves
            a few milliradians in that time).
        torque_law: ``"linearized"`` (default): the impedance law is linearised about the state
            of a tick's first physics step and evaluated as an affine function of ``q``, ``q̇``
            (plus MuJoCo's exact ``qfrc_bias``) at every physics step of the tick
            (:meth:`~wiping.control.impedance.CartesianImpedance.linearize`); ``"exact"``: the
            full law at every physics step (module docstring).
        joint_speed_stop: the joint-speed monitor (default true): the cell stops
            (:class:`~wiping.errors.JointSpeedLimitError`; a run ends with the status
            ``joint_speed_limit``) when an arm joint stays above its rated speed (the robot
            spec's ``qd_max``) for longer than ``joint_speed_grace_s``, as the robot's safety
            would; false lets it run on (the recorded ``joint_speed_ratio`` still shows it).
        joint_speed_grace_s: how long a joint may stay above its rating before the monitor
            stops the cell, s, in [0, 0.1] (default 0.005): counted in consecutive physics
            steps, it stops after more than ``joint_speed_grace_s · physics_hz`` of them.
        ik: the differential IK's weights and limits (:class:`~wiping.control.ik.IKParams`);
            its ``frame_site`` is the point the cell positions, one of :data:`FRAME_SITES`.
        speed_governor: run the DMP's phase slower where its path would ask a joint for more than
            ``speed_margin`` of its rated speed (:mod:`wiping.control.governor`; default on).
        speed_margin: m of eq. (G2), the share of the rated joint speeds the governed path may
            ask for, in (0, 1] (default 0.95).
        speed_window_rad: w of eq. (G3), the governor's look-ahead and smoothing in phase, rad,
            in [0.01, 1] (default 0.3).
    """

    physics_hz: float = 1000.0
    task_hz: float = 250.0
    setpoint_mode: str = "interpolate"
    dynamics_every: int = 4
    torque_law: str = "linearized"
    joint_speed_stop: bool = True
    joint_speed_grace_s: float = 0.005
    ik: IKParams = field(default_factory=IKParams)
    speed_governor: bool = True
    speed_margin: float = 0.95
    speed_window_rad: float = 0.3

    def __post_init__(self) -> None:
        super().__post_init__()
        physics = check_range("physics_hz", self.physics_hz, MIN_RATE_HZ, MAX_PHYSICS_HZ)
        task = check_finite("task_hz", self.task_hz)
        if not MIN_RATE_HZ <= task <= physics:
            raise ConfigError(
                f"task_hz must be in [{MIN_RATE_HZ:g}, physics_hz ({physics:g})], got {task:g}"
            )
        check_task_rate(self.task_hz, self.physics_hz)
        check_choice("setpoint_mode", self.setpoint_mode, SETPOINT_MODES)
        check_int("dynamics_every", self.dynamics_every, 1, 1000)
        check_choice("torque_law", self.torque_law, TORQUE_LAWS)
        if not isinstance(self.joint_speed_stop, bool):
            raise ConfigError(
                f"joint_speed_stop must be true or false, got {self.joint_speed_stop!r}"
            )
        check_range("joint_speed_grace_s", self.joint_speed_grace_s, 0.0, MAX_JOINT_SPEED_GRACE_S)
        if not isinstance(self.ik, IKParams):
            raise ConfigError(f"ik must be an IKParams, got {type(self.ik).__name__}")
        check_choice("ik.frame_site", self.ik.frame_site, FRAME_SITES)
        _ = self.governor  # checks speed_margin and speed_window_rad

    @property
    def governor(self) -> GovernorParams:
        """The tempo governor's settings (``speed_margin``, ``speed_window_rad``)."""
        return GovernorParams(self.speed_margin, self.speed_window_rad)

    @property
    def substeps(self) -> int:
        """Physics steps per task tick."""
        return round(self.physics_hz / self.task_hz)


@dataclass(frozen=True)
class CellConfig:
    """Everything that defines one cell.

    Attributes:
        scene: robot, table surface, tool (:class:`~wiping.scene.builder.SceneParams`).
        sensor: F/T noise, bias and filter (:class:`~wiping.control.sensor.SensorParams`).
        control: rates, impedance gains, IK (:class:`ControlParams`).
        safety_limit_n: the cell stops (:class:`~wiping.errors.DivergenceError`) when the measured
            contact force exceeds this, N, > 0 (default: no limit; a scenario sets
            ``force.safety_limit_n``).
        seed: seed of the sensor-noise generator, >= 0.
    """

    scene: SceneParams = field(default_factory=SceneParams)
    sensor: SensorParams = field(default_factory=SensorParams)
    control: ControlParams = field(default_factory=ControlParams)
    safety_limit_n: float = math.inf
    seed: int = 0

    def __post_init__(self) -> None:
        for name, cls in (
            ("scene", SceneParams),
            ("sensor", SensorParams),
            ("control", ControlParams),
        ):
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise ConfigError(
                    f"{name} must be of type {cls.__name__}, got {type(value).__name__}"
                )
        check_filter_rate(self.sensor.filter_hz, self.control.physics_hz)
        if not self.safety_limit_n > 0.0:
            raise ConfigError(f"safety_limit_n must be > 0, got {self.safety_limit_n!r}")
        check_int("seed", self.seed, 0)

    @property
    def robot(self) -> str:
        """Robot name (``scene.robot``)."""
        return self.scene.robot
