# The same checks as `make lint` (and so as CI's `make test`), run by `pre-commit` before each commit:
#   pip install pre-commit && pre-commit install
# Local hooks on the project's own .venv (`make venv`), so the versions are those of requirements.lock.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check src tests scripts benchmarks examples
        language: system
        pass_filenames: false
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check src tests scripts benchmarks examples
        language: system
        pass_filenames: false
        types: [python]
      - id: import-linter
        name: import-linter contracts (pyproject.toml)
        entry: .venv/bin/lint-imports
        language: system
        pass_filenames: false
        types: [python]
      - id: mypy
        name: mypy (src/, pyproject.toml [tool.mypy])
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        types: [python]
