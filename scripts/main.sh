#!/usr/bin/env bash
# The main job: build, then simulate the seed arm (lin2010) tracking sines in air and in sea
# water; writes CSV, plots and a summary to out/lin2010/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/hydroarm simulate lin2010 --out out/lin2010 "$@"
