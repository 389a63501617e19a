# Install once with `pre-commit install`; run on everything with `pre-commit run --all-files`.
# The ruff rev follows the ruff pinned in environment.txt, so the hook and `make test` agree.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff-check
        files: ^(hosekit|tests|benchmarks)/
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v6.0.0
    hooks:
      - id: trailing-whitespace
        exclude: \.(ipynb|csv|png|gif)$
      - id: end-of-file-fixer
        exclude: \.(ipynb|csv|png|gif)$
