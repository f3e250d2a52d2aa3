"""Leaf helpers that every layer may use: argument checks (:mod:`~wiping.util.validation`),
crash-safe file writes (:mod:`~wiping.util.atomic`) and the per-tick cross product
(:mod:`~wiping.util.vec3`). They import nothing of the package but :mod:`wiping.errors`."""
