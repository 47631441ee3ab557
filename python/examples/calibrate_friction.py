"""Calibrating the friction coefficient to a target peak q/p over a batch of runs.

Each friction coefficient on a grid is run on several packings (seeds) at once on a process
pool (``dimdem.map``); the ensemble mean of the peak q/p and its standard error are tabulated,
and the coefficient that reaches the target is found by linear interpolation between the two
grid points around it (the peak grows with mu).

    python python/examples/calibrate_friction.py [--target 0.6] [--scene S.toml] [--seeds 3]
"""

from __future__ import annotations

import argparse
import statistics
import warnings

import dimdem


def peak(job):
    """One run: (mu, seed, peak q/p). At the top level, so a process pool can send it."""
    scene, mu, seed = job
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = dimdem.run(scene.replace({"material": {"friction": mu}, "particles": {"seed": seed}}))
    return mu, seed, res.summary["peak_q_over_p"]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", type=float, default=0.6, help="the peak q/p to reach")
    ap.add_argument("--scene", help="scene file (default: the built-in default scene)")
    ap.add_argument("--mu", type=float, nargs="+", default=[0.1, 0.25, 0.5, 0.8], help="the grid")
    ap.add_argument("--seeds", type=int, default=3, help="packings per coefficient")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    a = ap.parse_args(argv)
    scene = dimdem.Scene.load(a.scene) if a.scene else dimdem.Scene.default()
    jobs = [(scene, mu, seed) for mu in a.mu for seed in range(1, a.seeds + 1)]
    results = dimdem.map(peak, jobs, max_workers=a.workers)
    table = []
    print(f"{'mu':>6} {'peak q/p':>9} {'s.e.':>7}")
    for mu in a.mu:
        peaks = [p for m, _, p in results if m == mu]
        mean = statistics.fmean(peaks)
        se = statistics.stdev(peaks) / len(peaks) ** 0.5 if len(peaks) > 1 else float("nan")
        table.append((mu, mean))
        print(f"{mu:6.3f} {mean:9.4f} {se:7.4f}")
    for (m0, p0), (m1, p1) in zip(table, table[1:]):
        if (p0 - a.target) * (p1 - a.target) <= 0 and p1 != p0:
            mu = m0 + (a.target - p0) * (m1 - m0) / (p1 - p0)
            print(f"mu = {mu:.4f} reaches peak q/p = {a.target} (between {m0} and {m1})")
            return
    print(f"peak q/p = {a.target} is outside the grid's range {table[0][1]:.4f} .. {table[-1][1]:.4f}")


if __name__ == "__main__":
    main()
