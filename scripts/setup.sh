#!/usr/bin/env bash
# Build the project into ./.venv: the Rust engine, its Python bindings and the package,
# with the test dependencies. Idempotent; needs only python3 (3.11+), cargo and the registries.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv 2>/dev/null || { "$PY" -m pip install --user -q 'virtualenv>=20,<21' && "$PY" -m virtualenv -q .venv; }
fi
.venv/bin/python -m pip install -q --upgrade 'pip>=24' 'maturin>=1.7,<2'
# maturin develop builds the extension in release mode and installs the package editable,
# with the test extras (pin, mujoco, pytest, hypothesis)
VIRTUAL_ENV="$PWD/.venv" .venv/bin/maturin develop --release --extras test -q
.venv/bin/python -c "import hydroarm" 
