#!/usr/bin/env bash
# Creates .venv if needed and installs gerona into it (editable, with its dev extras) when the venv lacks it
# or pyproject.toml changed since it was installed. Idempotent; scripts/test.sh and .ci/run call it. The
# README's first command (`python3 -m venv .venv && .venv/bin/pip install -e '.[dev]'`) leaves a venv this
# script accepts as installed: the stamp is pip's own record of the install (gerona-*.dist-info).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
stamp=$(ls -d .venv/lib/python3*/site-packages/gerona-*.dist-info 2>/dev/null | head -n 1 || true)
if ! .venv/bin/python -c "import gerona, pytest, hypothesis, ruff, mypy, importlinter, xdist" >/dev/null 2>&1 \
   || [ -z "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "install: installing gerona with its dev extras into .venv" >&2
  .venv/bin/python -m pip install --quiet --upgrade pip >/dev/null
  .venv/bin/python -m pip install --quiet -e '.[dev]'
  touch .venv/lib/python3*/site-packages/gerona-*.dist-info
fi
