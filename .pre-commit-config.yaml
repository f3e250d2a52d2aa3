# The same checks as CI (`make lint typecheck`), with the same tools: the versions that
# `make test` installed into .venv from constraints.txt, not copies pinned a second time here.
# Set up once with `.venv/bin/pip install pre-commit && .venv/bin/pre-commit install`.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi, jupyter]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types_or: [python, pyi, jupyter]
      - id: mypy
        name: mypy (strict, wiping/)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        types: [python]
