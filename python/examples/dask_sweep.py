"""A sweep of the damping ratio on a Dask cluster: replicas of each setting run by the cluster's
workers through ``dimdem.map`` (any concurrent.futures executor), the ensemble mean of the
peak q/p and its standard error per setting.

    python python/examples/dask_sweep.py [--scheduler tcp://host:8786] [--scene S.toml]

Without ``--scheduler`` it starts a LocalCluster of the machine's cores; on a cluster, start a
scheduler and workers (``dask scheduler``, ``dask worker``, or dask-jobqueue's SLURMCluster) and
give its address. The bits of every run are the same whichever worker ran it.
"""

from __future__ import annotations

import argparse
import statistics
import warnings

import dimdem


def peak(job):
    scene, xi, seed = job
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = dimdem.run(scene.replace({"numerics": {"damping_ratio": xi}, "particles": {"seed": seed}}))
    return xi, res.summary["peak_q_over_p"]


def main(argv=None) -> None:
    from distributed import Client, LocalCluster

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scheduler", help="a running Dask scheduler's address (default: a LocalCluster)")
    ap.add_argument("--scene", help="scene file (default: the built-in default scene)")
    ap.add_argument("--xi", type=float, nargs="+", default=[0.01, 0.05, 0.2])
    ap.add_argument("--replicas", type=int, default=4)
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: the cores)")
    a = ap.parse_args(argv)
    scene = dimdem.Scene.load(a.scene) if a.scene else dimdem.Scene.default()
    if a.scheduler:
        client, cluster = Client(a.scheduler), None
    else:
        n = a.workers or dimdem.default_workers()
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, dashboard_address=None)
        client = Client(cluster)
    try:
        jobs = [(scene, xi, seed) for xi in a.xi for seed in range(1, a.replicas + 1)]
        results = dimdem.map(peak, jobs, executor=client.get_executor())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(f"{'xi':>6} {'peak q/p':>9} {'s.e.':>7}")
    for xi in a.xi:
        peaks = [p for x, p in results if x == xi]
        se = statistics.stdev(peaks) / len(peaks) ** 0.5 if len(peaks) > 1 else float("nan")
        print(f"{xi:6.3f} {statistics.fmean(peaks):9.4f} {se:7.4f}")


if __name__ == "__main__":
    main()
