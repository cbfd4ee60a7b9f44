"""Shared fixtures: the CLI binary the arrays are checked against, and small scenes."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def cli():
    """Runs `penumbra ARGS...`; the binary of the same checkout (cargo's build), or PENUMBRA_CLI."""
    binary = pathlib.Path(os.environ.get("PENUMBRA_CLI", REPO / "target" / "debug" / "penumbra"))
    assert binary.exists(), f"{binary} is missing: build the CLI (cargo build -p penumbra-cli) or set PENUMBRA_CLI"

    def run(*args, check=True):
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"penumbra {' '.join(map(str, args))} failed: {done.stderr}")
        return done

    return run
