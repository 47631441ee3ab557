"""The examples run, on the small scene, and say what they should."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from conftest import REPO, SMALL

EXAMPLES = REPO / "python" / "examples"


def run(name, *args):
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def table(out: str) -> dict:
    """The rows `value  mean  se` of an example's table."""
    rows = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            try:
                rows[float(parts[0])] = (float(parts[1]), float(parts[2]))
            except ValueError:
                pass
    return rows


def test_element_test_draws_its_curve(tmp_path):
    png = tmp_path / "curve.png"
    out = run("element_test.py", SMALL, "--out", png)
    assert "status ok" in out and "peak q/p" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_calibration_finds_the_friction_between_its_grid_points():
    # the default scene, sheared to eps_a = 0.10, where the peak is the friction's (at the small
    # strains of the small scene a dense low-friction packing is the stiffer one)
    out = run("calibrate_friction.py", "--mu", 0.1, 0.6, "--seeds", 2, "--target", 0.6, "--workers", 2)
    rows = table(out)
    assert list(rows) == [0.1, 0.6]
    # friction raises the peak: the calibration's premise, and a physics check of the batch
    assert rows[0.1][0] < rows[0.6][0]
    if rows[0.1][0] < 0.6 < rows[0.6][0]:
        assert "reaches peak q/p = 0.6" in out
    else:
        assert "outside the grid" in out


def test_the_dask_sweep_tabulates_every_setting():
    if os.environ.get("DIMDEM_TEST_NO_DASK") == "1":
        pytest.skip("DIMDEM_TEST_NO_DASK=1: Dask not tested")
    out = run("dask_sweep.py", "--scene", SMALL, "--xi", 0.05, 0.2, "--replicas", 2, "--workers", 2)
    rows = table(out)
    assert list(rows) == [0.05, 0.2] and all(0 < m < 2 for m, _ in rows.values())
