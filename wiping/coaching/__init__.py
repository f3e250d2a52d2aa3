"""Coaching part of a path: by the tutor's force, eq. (18), or by a pointing gesture, eq. (19)."""

from wiping.coaching.force import ForceCoaching, ForceCoachingGains, dead_zone
from wiping.coaching.gesture import GestureCoaching, GestureGains, gesture_error

__all__ = [
    "ForceCoaching",
    "ForceCoachingGains",
    "GestureCoaching",
    "GestureGains",
    "dead_zone",
    "gesture_error",
]
