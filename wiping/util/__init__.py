"""Leaf helpers that every layer may use: argument checks (:mod:`~wiping.util.validation`) and
crash-safe file writes (:mod:`~wiping.util.atomic`). They import nothing of the package but
:mod:`wiping.errors`."""
