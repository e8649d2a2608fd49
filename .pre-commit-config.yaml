# The checks of .ci/run before each commit: `pip install pre-commit && pre-commit install`.
# ruff is the project's own (pip install -e ".[test]"), so the hooks and CI run the same version and rules.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check (lint and numpydoc docstrings)
        entry: ruff check
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check
        language: system
        types: [python]
      - id: fast-tests
        name: fast tests (python -m pytest -n 2 -m "not slow")
        entry: python -m pytest -n 2 -m "not slow" -q
        language: system
        pass_filenames: false
        always_run: true
