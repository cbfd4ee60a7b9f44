#!/usr/bin/env bash
# The whole test suite, on lavapipe when the machine has no GPU (headless Chromium for the
# report test; Xvfb and the X client libraries winit opens for the viewer's window tests,
# crates/penumbra-cli/tests/view.rs, which start their own X server; python3-venv for the
# Python package's tests, scripts/test_python.sh, which run after cargo's on the same build).
set -euo pipefail
cd "$(dirname "$0")/.."
extra_packages=(chromium xvfb libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6 libx11-xcb1 python3-venv)
source scripts/setup.sh
# penumbra-py is a Python extension module: pytest tests it, as the wheel pip builds.
cargo test --workspace --exclude penumbra-py --locked
bash scripts/test_python.sh
