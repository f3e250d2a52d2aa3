"""Visualisation: Rerun recordings (:mod:`wiping.viz.rerun_log`) and offscreen MP4 video
(:mod:`wiping.viz.video`).

Both are imported lazily by the runner; importing :mod:`wiping.viz` itself pulls in neither
``rerun`` nor the video encoder.
"""
