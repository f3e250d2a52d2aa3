"""The wiping cell's MuJoCo scene: robot specs, table surfaces and the model builder."""

from wiping.scene.builder import SceneParams, build_model, build_spec
from wiping.scene.robots import RobotSpec, get_robot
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
    "surface_height",
    "surface_normal",
]
