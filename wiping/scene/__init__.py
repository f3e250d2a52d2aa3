"""The wiping cell's MuJoCo scene: the robot registry, table surfaces and the model builder."""

from wiping.scene.builder import SceneParams, build_model, build_spec
from wiping.scene.robots import RobotSpec, get_robot, register_robot, robot_names
from wiping.scene.surface import SurfaceParams, surface_height, surface_normal
from wiping.scene.tool import ToolParams

__all__ = [
    "RobotSpec",
    "SceneParams",
    "SurfaceParams",
    "ToolParams",
    "build_model",
    "build_spec",
    "get_robot",
    "register_robot",
    "robot_names",
    "surface_height",
    "surface_normal",
]
