# The checks of .ci/run, before each commit: `pre-commit install` once, then they run on
# `git commit` (or `pre-commit run --all-files`). Local hooks with `language: system` use the
# tools installed in the active environment (`pip install -e '.[test]'`), so nothing is fetched
# from the internet. The tests (without the slow ones, about 15 s) run before a push
# (`pre-commit install --hook-type pre-push`) or by hand (`pre-commit run --hook-stage manual`).
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check tiltgain tests benchmarks docs/scripts
        language: system
        types: [python]
        pass_filenames: false
      - id: mypy
        name: mypy tiltgain
        entry: mypy tiltgain
        language: system
        types: [python]
        pass_filenames: false
      - id: mypy-strict
        name: mypy --strict on the numerical core
        entry: mypy --strict tiltgain/linear tiltgain/design tiltgain/nonlinear tiltgain/params.py tiltgain/units.py tiltgain/errors.py tiltgain/config.py
        language: system
        types: [python]
        pass_filenames: false
      - id: module-sizes
        name: no module over 450 lines
        entry: scripts/module_sizes.sh
        language: system
        types: [python]
        pass_filenames: false
      - id: lint-imports
        name: import-linter layer contracts
        entry: lint-imports
        language: system
        types: [python]
        pass_filenames: false
      - id: pytest
        name: pytest (not slow)
        entry: pytest -q -m "not slow"
        language: system
        types: [python]
        pass_filenames: false
        stages: [pre-push, manual]
