#!/usr/bin/env bash
# Compares two folders written by scripts/sl_snapshot.sh: every EXR (S_l and radiance of each
# technique × scene) channel by channel, within TOLERANCE (default 1e-6). Exit 1 on a difference.
#
#   scripts/sl_diff.sh BEFORE AFTER [TOLERANCE]
set -euo pipefail
cd "$(dirname "$0")/.."
exec cargo run --release --quiet -p penumbra --example sl_diff -- "$@"
