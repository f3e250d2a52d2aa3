"""Robot specifications: joint names, limits and the ``home`` posture of the two KUKA arms.

The numbers are public spec values (see ``docs/simulation.md``); the MJCF files in
``models/`` carry the same ranges (radians) and torque limits (motor ``ctrlrange``), which
``tests/test_robots.py`` checks. Velocity limits exist only here (MuJoCo has no joint velocity
limit); the IK layer uses them.

``home`` puts the tool (flange-to-tip length :data:`TOOL_LENGTH_M`) straight down over the work
point (x = 0.55 m, y = 0) with its tip 3 cm above the default table top (z = 0.35 m), joints 1, 3,
5, 7 at 0.
Over the stroke x in [0.40, 0.70] m the elbow (joint 4) then stays between about 45 and 110 deg of
bend and the wrist (joint 6) between 60 and 95 deg: away from the limits (120 deg) and from the
stretched-arm and wrist (joint 6 = 0) singularities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wiping._validation import check_choice

#: Directory holding the MJCF files (``<repo>/models``).
MODELS_DIR: Path = Path(__file__).resolve().parents[2] / "models"

#: Flange to pad bottom along the tool axis (``models/tool.xml``), m.
TOOL_LENGTH_M: float = 0.13

JOINT_NAMES: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"actuator{i}" for i in range(1, 8))


def _deg(values: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


@dataclass(frozen=True)
class RobotSpec:
    """Static description of one arm (all angles in rad, velocities in rad/s, torques in N m).

    Attributes:
        name: ``"iiwa14"`` or ``"lwr4"``.
        xml_path: the robot's MJCF file.
        joint_names: ``joint1`` .. ``joint7``.
        q_min, q_max: joint position limits (same as the MJCF ``range``).
        qd_max: spec joint velocity limits.
        tau_max: spec joint torque limits (the actuators' ``ctrlrange`` is ``[-tau_max, tau_max]``).
        home: the ``home`` keyframe of the arm.
    """

    name: str
    xml_path: Path
    joint_names: tuple[str, ...]
    q_min: tuple[float, ...]
    q_max: tuple[float, ...]
    qd_max: tuple[float, ...]
    tau_max: tuple[float, ...]
    home: tuple[float, ...]

    @property
    def ndof(self) -> int:
        """Number of arm joints (7)."""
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

_ROBOTS: dict[str, RobotSpec] = {
    "iiwa14": RobotSpec(
        name="iiwa14",
        xml_path=MODELS_DIR / "iiwa14.xml",
        joint_names=JOINT_NAMES,
        q_min=tuple(-v for v in _IIWA_RANGE),
        q_max=_IIWA_RANGE,
        qd_max=_deg((85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0)),
        tau_max=(320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0),
        home=(0.0, 0.4049, 0.0, -1.4446, 0.0, 1.2921, 0.0),
    ),
    "lwr4": RobotSpec(
        name="lwr4",
        xml_path=MODELS_DIR / "lwr4.xml",
        joint_names=JOINT_NAMES,
        q_min=tuple(-v for v in _LWR_RANGE),
        q_max=_LWR_RANGE,
        qd_max=_deg((110.0, 110.0, 128.0, 128.0, 204.0, 184.0, 184.0)),
        tau_max=(176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0),
        home=(0.0, -0.4372, 0.0, 1.353, 0.0, -1.3514, 0.0),
    ),
}

#: Valid robot names.
ROBOT_NAMES: tuple[str, ...] = tuple(_ROBOTS)


def get_robot(name: str) -> RobotSpec:
    """Return the :class:`RobotSpec` called ``name``.

    Raises:
        ConfigError: ``robot must be one of 'iiwa14', 'lwr4', got 'xyz'``.
    """
    check_choice("robot", name, ROBOT_NAMES)
    return _ROBOTS[name]


def robot_names() -> tuple[str, ...]:
    """The names of the registered robots."""
    return ROBOT_NAMES
