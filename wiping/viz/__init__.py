"""Visualisation: Rerun recordings and offscreen MP4 video.

- :mod:`wiping.viz.geometry`: a MuJoCo model's geoms as Rerun archetypes and entity paths;
- :mod:`wiping.viz.recorder`: :class:`~wiping.viz.recorder.RerunRecorder`, one run as one
  recording; :mod:`wiping.viz.sink`: where it goes (``.rrd`` file, native viewer, or a running
  server) and its options; :mod:`wiping.viz.layout`: its entity paths, static scene and
  blueprint; :mod:`wiping.viz.frames`: its display frames;
- :mod:`wiping.viz.server`: the served gRPC proxy and web viewer of ``--rerun serve``;
- :mod:`wiping.viz.video`: offscreen MP4;
- :mod:`wiping.viz.bench`: what recording costs a 1 kHz loop.

They are imported lazily by the taps; importing :mod:`wiping.viz` itself pulls in neither
``rerun`` nor the video encoder.
"""
