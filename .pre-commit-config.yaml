# pre-commit (https://pre-commit.com): `pip install pre-commit && pre-commit install` runs these
# before each commit; the tests run the same checks (tests/test_style.py), configured in
# pyproject.toml.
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
