"""Weak scaling of FEM×DEM (#27): twice the cells on twice the workers should take the same
wall time per Newton iteration.

    python bench/fem_dem_weak.py [--steps 2] [--nx 2] [--ny 4] [--workers 1 2] [--rate 2e-5]

The biaxial problem of python/examples/biaxial_fem_dem.py (125-sphere cells, no imperfection)
on an nx × (ny·w) mesh for w workers of a process pool, so that every worker owns the same
number of cells, solved for STEPS load steps of the example's size. Prints, per worker count,
the cells, the Newton iterations, the wall time per iteration (the cells' batch and the FE
work apart), the DEM seconds summed over the cells per iteration, the DEM steps per cell per
iteration, and the weak-scaling efficiency, the one-worker wall per iteration over this
one's (1 is perfect). The machine is shared: compare figures of one run.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python" / "examples"))
import biaxial_fem_dem as example  # noqa: E402

import dimdem  # noqa: E402


def solve(nx: int, ny: int, steps: int, workers: int, strain_per_step: float, rate: float):
    scene = dimdem.Scene.load(example.SAMPLE)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        model, width, height = example.build(nx, ny, scene, rate, pool, imperfection=False)
        _, f_conf, dofs, held, top_y = example.loading(model, width, height)
        reports, t0 = [], time.perf_counter()
        for k in range(1, steps + 1):
            values = np.concatenate([np.zeros(held), np.full(top_y.size, -strain_per_step * height * k)])
            reports.append(model.solve(dofs, values, external=f_conf))
        wall = time.perf_counter() - t0
    return len(model.snapshots), reports, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2)
    ap.add_argument("--nx", type=int, default=2)
    ap.add_argument("--ny", type=int, default=4)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rate", type=float, default=2e-5,
                    help="the cells' strain rate (1/T0; the example's 2e-4 leaves ~25 DEM steps per iteration)")
    a = ap.parse_args()
    base = None
    print(f"{'workers':>7} {'cells':>5} {'iterations':>10} {'batch s/it':>10} {'FE s/it':>8} "
          f"{'DEM s/it':>9} {'DEM steps':>9} {'wall s/it':>9} efficiency")
    for w in a.workers:
        cells, reports, wall = solve(a.nx, a.ny * w, a.steps, w, 0.002, a.rate)
        its = sum(r.iterations for r in reports)
        batch = sum(b for r in reports for b, _ in r.wall) / its
        fe = sum(f for r in reports for _, f in r.wall) / its
        dem = sum(sum(r.dem_seconds) for r in reports) / its
        per_it = wall / its
        steps = np.mean([m for r in reports for m, _ in r.dem_steps])
        base = base or per_it
        print(f"{w:7d} {cells:5d} {its:10d} {batch:10.3f} {fe:8.3f} {dem:9.3f} {steps:9.0f} {per_it:9.3f} "
              f"{base / per_it:.2f}", flush=True)


if __name__ == "__main__":
    main()
