# pre-commit (https://pre-commit.com): `pip install pre-commit && pre-commit install` runs these
# before each commit; the tests run the same checks (tests/test_style.py), configured in
# pyproject.toml. `pre-commit install` also installs the commit-msg hook below (a subject of at
# most 72 characters, the detail in the body).
default_install_hook_types: [pre-commit, commit-msg]
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.6.9
    hooks:
      - id: ruff
        args: [--fix]
      - id: ruff-format
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v4.6.0
    hooks:
      - id: check-toml
      - id: check-yaml
      - id: end-of-file-fixer
        exclude: \.(png|gif)$
      - id: trailing-whitespace
        exclude: \.(png|gif)$
  - repo: local
    hooks:
      - id: commit-subject-length
        name: commit subject of at most 72 characters
        language: pygrep
        entry: '\A[^\n]{73,}'
        args: [--multiline]
        stages: [commit-msg]
