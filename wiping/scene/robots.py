"""The robot registry: a robot is a way to get its MJCF plus a small :class:`RobotSpec`.

Nothing outside the robot definitions (this module, :mod:`wiping.scene.panda` and the MJCF files in
``models/``) knows a joint name or a particular arm: the scene builder, the controllers and the
scenario schema take everything from the spec of the robot named in the configuration
(:func:`get_robot`, :func:`robot_names`).

What every robot's MJCF must provide (the scene builder, impedance and IK rely on it):

* a fixed base (no free joint) and ``ndof`` hinge joints, the arm's, occupying qpos/dofs
  ``0 .. ndof − 1`` in the order of ``joint_names``;
* ``ndof`` gear-1 ``motor`` actuators, actuator ``i`` on dof ``i``, named ``actuator_names``, with
  ``ctrlrange = [−tau_max, tau_max]``;
* joint ``range`` equal to ``[q_min, q_max]`` (radians, ``<compiler angle="radian"/>``);
* the flange site ``attachment_site`` (the spec's name for it), its +z axis pointing out of the
  flange (the tool's ``tool`` body is placed there with the same pose);
* a keyframe ``home`` (the builder overwrites its qpos with ``home`` and the sponge at 0);
* visual geoms in group 2 without contacts, collision geoms in group 3 with contype 2 and
  conaffinity 0 (they touch the table only).

Velocity limits exist only in the spec (MuJoCo has no joint velocity limit); the IK uses them.

The KUKA arms (``iiwa14``, ``lwr4``) are MJCF files in ``models/``; the numbers are public spec
values (iiwa 14 R820 and LWR 4+ data sheets), and their files carry the same ranges and torque
limits, which ``tests/test_robots.py`` checks. ``home`` puts the tool (flange-to-tip length
:data:`TOOL_LENGTH_M`) straight down over the work point (x = 0.55 m, y = 0) with its tip 3 cm above
the default table top (z = 0.35 m), joints 1, 3, 5, 7 at 0. Over the stroke x in [0.40, 0.70] m the
KUKA elbow (joint 4) then stays between about 45 and 110 deg of bend and the wrist (joint 6) between
60 and 95 deg: away from the limits (120 deg) and from the stretched-arm and wrist (joint 6 = 0)
singularities.

The Franka Emika Panda (``panda``) is compiled from the URDF of the optional package
``example-robot-data`` (extra ``robots``); see :mod:`wiping.scene.panda`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wiping.errors import ConfigError
from wiping.scene import panda
from wiping.util.resources import data_dir
from wiping.util.validation import check_choice

#: Directory holding the MJCF files: the bundled ``models/`` (:mod:`wiping.util.resources`).
MODELS_DIR: Path = data_dir("models")

#: Flange to pad bottom along the tool axis (``models/tool.xml``), m.
TOOL_LENGTH_M: float = 0.13

#: Name of the flange site every robot model carries.
ATTACHMENT_SITE: str = "attachment_site"

#: Joint and actuator names of the two KUKA models.
KUKA_JOINT_NAMES: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
KUKA_ACTUATOR_NAMES: tuple[str, ...] = tuple(f"actuator{i}" for i in range(1, 8))


def _deg(values: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


def _read_text(path: Path) -> str:
    return path.read_text()


@dataclass(frozen=True)
class RobotSpec:
    """Static description of one arm (all angles in rad, velocities in rad/s, torques in N m).

    Attributes:
        name: registry name (``"iiwa14"``, ``"lwr4"``, ``"panda"``, ...).
        mjcf: zero-argument callable returning the arm's MJCF text (the module docstring lists
            what it must contain); it may raise :class:`~wiping.errors.ModelError` when the model
            cannot be obtained (e.g. an optional package is missing).
        joint_names: the arm's hinge joints, base to flange (dof ``i`` is ``joint_names[i]``).
        actuator_names: the arm's motors, actuator ``i`` on dof ``i``.
        q_min, q_max: joint position limits (same as the MJCF ``range``).
        qd_max: spec joint velocity limits (> 0).
        tau_max: spec joint torque limits (the actuators' ``ctrlrange`` is ``[-tau_max, tau_max]``).
        home: the ``home`` posture (tool straight down over the work point, see above).
        attachment_site: the flange site the tool is attached at.
    """

    name: str
    mjcf: Callable[[], str]
    joint_names: tuple[str, ...]
    actuator_names: tuple[str, ...]
    q_min: tuple[float, ...]
    q_max: tuple[float, ...]
    qd_max: tuple[float, ...]
    tau_max: tuple[float, ...]
    home: tuple[float, ...]
    attachment_site: str = ATTACHMENT_SITE

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        for field_name in ("actuator_names", "q_min", "q_max", "qd_max", "tau_max", "home"):
            size = len(getattr(self, field_name))
            if size != n:
                raise ConfigError(
                    f"robot {self.name!r}: {field_name} must have {n} entries (one per joint), "
                    f"got {size}"
                )
        lo, hi, home = np.array(self.q_min), np.array(self.q_max), np.array(self.home)
        if not (np.all(lo < hi) and np.all(lo <= home) and np.all(home <= hi)):
            raise ConfigError(f"robot {self.name!r}: need q_min < q_max and home within them")
        if min(self.qd_max) <= 0.0 or min(self.tau_max) <= 0.0:
            raise ConfigError(f"robot {self.name!r}: qd_max and tau_max must be > 0")

    @property
    def ndof(self) -> int:
        """Number of arm joints."""
        return len(self.joint_names)

    def arrays(self) -> dict[str, np.ndarray]:
        """Limits and home posture as fresh arrays (q_min, q_max, qd_max, tau_max, home)."""
        return {
            "q_min": np.array(self.q_min),
            "q_max": np.array(self.q_max),
            "qd_max": np.array(self.qd_max),
            "tau_max": np.array(self.tau_max),
            "home": np.array(self.home),
        }


_IIWA_RANGE = _deg((170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0))
_LWR_RANGE = _deg((170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 170.0))

_ROBOTS: dict[str, RobotSpec] = {}


def register_robot(spec: RobotSpec, *, replace: bool = False) -> RobotSpec:
    """Add ``spec`` to the registry under ``spec.name`` and return it.

    Raises:
        ConfigError: ``robot 'iiwa14' is already registered`` (unless ``replace``).
    """
    if not isinstance(spec, RobotSpec):
        raise ConfigError(f"spec must be a RobotSpec, got {type(spec).__name__}")
    if spec.name in _ROBOTS and not replace:
        raise ConfigError(f"robot {spec.name!r} is already registered")
    _ROBOTS[spec.name] = spec
    return spec


def robot_names() -> tuple[str, ...]:
    """Names of the registered robots, in registration order."""
    return tuple(_ROBOTS)


def get_robot(name: str) -> RobotSpec:
    """Return the :class:`RobotSpec` called ``name``.

    Raises:
        ConfigError: ``robot must be one of 'iiwa14', 'lwr4', 'panda', got 'xyz'``.
    """
    check_choice("robot", name, robot_names())
    return _ROBOTS[name]


register_robot(
    RobotSpec(
        name="iiwa14",
        mjcf=functools.partial(_read_text, MODELS_DIR / "iiwa14.xml"),
        joint_names=KUKA_JOINT_NAMES,
        actuator_names=KUKA_ACTUATOR_NAMES,
        q_min=tuple(-v for v in _IIWA_RANGE),
        q_max=_IIWA_RANGE,
        qd_max=_deg((85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0)),
        tau_max=(320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0),
        home=(0.0, 0.4049, 0.0, -1.4446, 0.0, 1.2921, 0.0),
    )
)
register_robot(
    RobotSpec(
        name="lwr4",
        mjcf=functools.partial(_read_text, MODELS_DIR / "lwr4.xml"),
        joint_names=KUKA_JOINT_NAMES,
        actuator_names=KUKA_ACTUATOR_NAMES,
        q_min=tuple(-v for v in _LWR_RANGE),
        q_max=_LWR_RANGE,
        qd_max=_deg((110.0, 110.0, 128.0, 128.0, 204.0, 184.0, 184.0)),
        tau_max=(176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0),
        home=(0.0, -0.4372, 0.0, 1.353, 0.0, -1.3514, 0.0),
    )
)
register_robot(
    RobotSpec(
        name=panda.NAME,
        mjcf=panda.mjcf,
        joint_names=panda.JOINT_NAMES,
        actuator_names=panda.ACTUATOR_NAMES,
        q_min=panda.Q_MIN,
        q_max=panda.Q_MAX,
        qd_max=panda.QD_MAX,
        tau_max=panda.TAU_MAX,
        home=panda.HOME,
        attachment_site=ATTACHMENT_SITE,
    )
)
