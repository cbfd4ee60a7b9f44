#!/usr/bin/env bash
# The whole test suite, on lavapipe when the machine has no GPU (headless Chromium for the
# report test; Xvfb and the X client libraries winit opens for the viewer's window tests,
# crates/penumbra-cli/tests/view.rs, which start their own X server).
set -euo pipefail
cd "$(dirname "$0")/.."
extra_packages=(chromium xvfb libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6 libx11-xcb1)
source scripts/setup.sh
cargo test --workspace --locked
