"""Shared fixtures: the repository's paths and the command-line binary the Python package is
compared with."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "vtk" / "scene.toml"   # 125 spheres, isotropic then triaxial: ~0.3 s
SHEAR = REPO / "tests" / "vtk" / "shear.toml"   # simple shear through a flip of the cell


def cli_path() -> pathlib.Path:
    """The `dimdem` binary: $DIMDEM_BIN, else the one the README's test command builds
    (target/debug), else the release build. A missing binary fails the tests that need it."""
    env = os.environ.get("DIMDEM_BIN")
    candidates = [pathlib.Path(env)] if env else [REPO / "target" / "debug" / "dimdem",
                                                   REPO / "target" / "release" / "dimdem"]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    pytest.fail(f"no dimdem binary at {', '.join(map(str, candidates))}: run `cargo build` or set DIMDEM_BIN")


@pytest.fixture(scope="session")
def cli():
    """Runs the command line: cli(*args) -> CompletedProcess (text)."""
    binary = cli_path()

    def call(*args, check=True):
        return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, check=check)

    return call
