# pre-commit install   (once; then every commit runs these, with the venv's pinned tools)
# The hooks call the tools `make venv` installed (pyproject.toml's dev extra), so a commit is
# checked by exactly what `make lint` and CI run.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (flightplan_gis)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^flightplan_gis/
