"""Control stack of the wiping cell: F/T sensing, Cartesian impedance and the mink IK layer."""

from wiping.control.contact import pad_contact_force_world
from wiping.control.ik import IKParams, TaskIK
from wiping.control.impedance import CartesianImpedance, ImpedanceParams
from wiping.control.sensor import FTSensor, SensorParams

__all__ = [
    "CartesianImpedance",
    "FTSensor",
    "IKParams",
    "ImpedanceParams",
    "SensorParams",
    "TaskIK",
    "pad_contact_force_world",
]
