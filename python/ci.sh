#!/usr/bin/env bash
# The Python module's CI: installs the test requirements and the module from
# this checkout (`pip install ./python`, a release build with maturin), then
# runs its tests: the Python suite alone (`cargo test --release` runs it too,
# as tests/it/python.rs, when the module is installed).
#
# The extension builds into $CARGO_TARGET_DIR when set, else python/target
# (its own target dir: python/ is a separate Cargo package, so it never locks
# or rebuilds the root's target/).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
export PIP_DISABLE_PIP_VERSION_CHECK=1
python3 -m pip install -q numpy scipy pytest xarray matplotlib hypothesis
python3 -m pip install -q ./python
python3 -m pytest -q python/tests
echo "python/ci.sh: passed in $(( $(date +%s) - start )) s"
