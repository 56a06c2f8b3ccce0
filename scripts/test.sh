#!/usr/bin/env bash
# Build everything and run every test: the engine's Rust tests, then pytest (package, CLI,
# cross-checks against Pinocchio and MuJoCo, symbolic layer).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test,study
# the page tests open hydroarm's HTML in headless Chromium (Debian's package)
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "test: installing chromium with apt-get (for the page tests)" >&2
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null) \
      || echo "test: could not install chromium; the page tests will be skipped" >&2
  else
    echo "test: chromium is not installed (apt-get install chromium); the page tests will be skipped" >&2
  fi
fi
# `-p hydroarm-py` (which has no tests) makes Cargo resolve the engine's dependencies with the
# features the extension's build turned on (numpy's on num-complex and the like), so the
# engine library built above by maturin is reused for the examples and doc tests instead of
# built a second time (one whole release build of the crate: about a minute on two cores)
cargo test --release -p hydroarm -p hydroarm-py --locked
.venv/bin/python -m pytest tests
