#!/usr/bin/env bash
# Build everything and run every test: the engine's Rust tests, then pytest (package, CLI,
# cross-checks against Pinocchio and MuJoCo, symbolic layer).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo test --release -p hydroarm --locked
.venv/bin/python -m pytest tests
