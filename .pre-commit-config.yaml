# The checks CI runs before the tests (.ci/run), with the configuration in pyproject.toml.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff
        entry: ruff check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (strict on model/, shading/, scene/, spaces.py)
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
