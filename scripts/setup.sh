#!/usr/bin/env bash
# Build the project into ./.venv: the Rust engine, its Python bindings and the package.
# `setup.sh` alone installs what the main job needs; `setup.sh test,study` adds the extras
# (the test peers pin and mujoco, pytest; Dask and Parquet for sweeps). Idempotent; needs
# only python3 (3.11+), cargo and the registries.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
make_venv() { rm -rf .venv; "$PY" -m venv .venv >/dev/null 2>&1 && [ -x .venv/bin/pip ]; }
if [ ! -x .venv/bin/pip ]; then
  if ! make_venv; then
    # Debian's python3 ships venv separately (python3-venv); install it where we may
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
      echo "setup: installing python3-venv with apt-get" >&2
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
    fi
    make_venv || { echo "setup: cannot create a virtual environment with $PY (on Debian: apt-get install python3-venv)" >&2; exit 1; }
  fi
fi
.venv/bin/python -m pip install -q --upgrade 'pip>=24' 'maturin>=1.7,<2'
# maturin develop builds the extension in release mode and installs the package editable,
# with the extras asked for
EXTRAS=${1:-}
VIRTUAL_ENV="$PWD/.venv" .venv/bin/maturin develop --release ${EXTRAS:+--extras "$EXTRAS"} -q
.venv/bin/python -c "import hydroarm" 
