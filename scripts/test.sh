#!/usr/bin/env bash
# Runs the test suite on a fresh machine: creates .venv and installs gerona with its dev extras if needed
# (scripts/install.sh), then runs ruff, lint-imports (the layer order of pyproject.toml), the type checker
# (mypy over src/, configured by [tool.mypy] in pyproject.toml) and pytest. README's second command and .ci/run both call this.
# The tests marked `slow` (every README command, the benchmarks' quick runs) run when GERONA_SLOW=1, as
# .ci/run sets it. pytest runs on every core (pytest-xdist, `-n auto`); `--dist loadgroup` keeps each
# `xdist_group` (the README's commands, which share one scratch folder in order) on one worker. The whole
# suite, slow tests included, took 8.5 minutes on two cores with the kernels compiled (in one process 11.7,
# with other jobs beside it); `.ci/run`'s pytest on a fresh clone, the ROS tests included, 11.8 minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
.venv/bin/python -m ruff check src tests benchmarks
.venv/bin/lint-imports   # the layer order (pyproject.toml [tool.importlinter], docs/design.md "Layers")
.venv/bin/python -m mypy
# the planners' compiled kernels (numba, cached on disk) built once here, 37 s in a fresh clone, so that
# the parallel workers below load them from the cache instead of each compiling them
.venv/bin/python -c "from gerona.planning import footprint_clearance as a, grid_astar as b, inflation_edt as c, \
kinematic_field as d, line_checks as e, footprint_kernels as f, smoother_kernels as g, hybrid_kernels as h, \
reeds_shepp as i, car_smoothing as j; [m.ready() for m in (a, b, c, d, e, f, g, h, i, j)]"
if [ "${GERONA_SLOW:-0}" = 1 ]; then
  .venv/bin/python -m pytest -n auto --dist loadgroup "$@"
else
  .venv/bin/python -m pytest -n auto --dist loadgroup -m "not slow" "$@"
fi
