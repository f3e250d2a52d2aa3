"""What is read from a finished run: per-period metrics (:mod:`~wiping.analysis.periods`, the leaf
that cuts a series into periods, and :mod:`~wiping.analysis.metrics`), the surface-normal
metrics (:mod:`~wiping.analysis.normal`), the area coverage (:mod:`~wiping.analysis.coverage`)
and the figures (:mod:`wiping.analysis.figures`). Nothing here feeds the controller: the
control path (:mod:`wiping.control`, :mod:`wiping.cell`, :mod:`wiping.runner`) imports none of
it."""
