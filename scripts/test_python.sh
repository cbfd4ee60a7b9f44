#!/usr/bin/env bash
# The Python package's tests: builds the wheel from source into a fresh venv (maturin, the
# PEP 517 backend, from PyPI) with the [ray] and [test] extras, then runs pytest against the
# CLI binary of the same build, and the example study. Run by scripts/test.sh after
# `cargo test`, whose build it shares: one target folder, and the wheel built with the dev
# profile, whose settings are the tests' (Cargo.toml).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
# --profile dev: the settings `cargo test` built every library with, so nothing but penumbra-py
# and PyO3 compiles again (a user's `pip install` builds release instead).
MATURIN_PEP517_ARGS="--profile dev --locked" "$venv/bin/python" -m pip install --quiet "./crates/penumbra-py[ray,pandas,test]" matplotlib
# The CLI the arrays are checked against: built by `cargo test` already, so a no-op there.
cargo build --locked -p penumbra-cli
export PENUMBRA_CLI="$PWD/target/debug/penumbra"
"$venv/bin/python" -m pytest -q crates/penumbra-py/tests
"$venv/bin/python" examples/python/study.py --out target/python-example --width 96 --ray
