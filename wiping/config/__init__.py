"""Scenarios: the schema that composes the domain's parameter classes
(:mod:`~wiping.config.scenario`), reading and writing it as TOML with ``--set`` overrides
(:mod:`~wiping.config.io`), and the bundled scenario files."""
