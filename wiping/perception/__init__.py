"""Visual interaction: a simulated camera sees the tutor's hand and markers; a tracker finds them.

The layer between the cell (:mod:`wiping.scene`: the camera's pose and intrinsics live in the
model) and gesture coaching (:mod:`wiping.coaching.gesture`, eq. (19), which gets the tracked
positions instead of the tutor's script when ``coaching.perception = "camera"``):

* :mod:`~wiping.perception.renderer`: offscreen RGB-D rendering with MuJoCo's renderer (EGL or
  OSMesa), and the one-line check that it works;
* :mod:`~wiping.perception.tracker`: colour segmentation, back-projection with the depth, the
  marker centre from the visible surface, latency and dropouts;
* :mod:`~wiping.perception.visibility`: the ground truth the detections are scored against;
* :mod:`~wiping.perception.pipeline`: the camera of one run on the run's clock.
"""

from wiping.perception.pipeline import LOG_KEYS, CameraFrame, FrameObserver, Perception
from wiping.perception.renderer import CameraRenderer, check_offscreen_gl
from wiping.perception.tracker import Detection, Intrinsics, MarkerTracker, TrackerParams, detect

__all__ = [
    "LOG_KEYS",
    "CameraFrame",
    "CameraRenderer",
    "Detection",
    "FrameObserver",
    "Intrinsics",
    "MarkerTracker",
    "Perception",
    "TrackerParams",
    "check_offscreen_gl",
    "detect",
]
