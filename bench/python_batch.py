"""Batch scaling of dimdem.map: RUNS runs of the default scene (1,000 spheres; a different seed
each) on 1 and on 2 workers of each executor — the process pool, Dask's LocalCluster, and
mpi4py's MPIPoolExecutor when it is installed — and the speed-up of 2 workers over 1. The
machine is shared and noisy: compare within one run of this script.

    python bench/python_batch.py [RUNS]

(MPI: `mpiexec -n 2 python -m mpi4py.futures bench/python_batch.py` and then `-n 3`, one
manager and one or two workers, measure the MPI pool alone, one figure each; run without
mpiexec, the script measures the process pool and Dask, on 1 and 2 workers each.)

It first measures the machine's own ceiling, without any executor: the RUNS runs in one
process, then the same RUNS runs in each of two processes started at once (twice the work).
2·t1/t2 is what two cores give when no executor stands between and nothing is unbalanced;
two workers of any executor cannot beat it.
"""

import subprocess
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import dimdem


def one(seed):
    warnings.simplefilter("ignore", RuntimeWarning)
    res = dimdem.run(dimdem.Scene.default().replace({"particles": {"seed": seed}}))
    return res.summary["peak_q_over_p"]


def timed(executor_of, workers, runs):
    with executor_of(workers) as ex:
        dimdem.map(one, [1], executor=ex)   # start the workers and import dimdem in them
        t = time.perf_counter()
        peaks = dimdem.map(one, range(1, runs + 1), executor=ex)
        return time.perf_counter() - t, peaks


def dask(workers):
    from distributed import Client, LocalCluster

    class Ex:
        def __enter__(self):
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None)
            self.client = Client(self.cluster)
            return self.client.get_executor()

        def __exit__(self, *exc):
            self.client.close()
            self.cluster.close()

    return Ex()


def ceiling(runs):
    """The wall of `runs` runs in one process, and of the same runs in each of two processes
    at once (twice the work: the speed-up two cores give when nothing is unbalanced)."""
    def launch(seeds):
        return subprocess.Popen([sys.executable, __file__, "--seeds", *map(str, seeds)])

    seeds = list(range(1, runs + 1))
    t = time.perf_counter()
    launch(seeds).wait()
    one = time.perf_counter() - t
    t = time.perf_counter()
    procs = [launch(seeds), launch(seeds)]
    for p in procs:
        p.wait()
    two = time.perf_counter() - t
    return one, two


def main() -> None:
    if sys.argv[1:2] == ["--seeds"]:
        for seed in sys.argv[2:]:
            one(int(seed))
        return
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    executors = {"process pool": lambda n: ProcessPoolExecutor(max_workers=n)}
    try:
        import distributed  # noqa: F401
        executors["dask LocalCluster"] = dask
    except ImportError:
        pass
    try:
        from mpi4py.futures import MPIPoolExecutor
        from mpi4py import MPI
        size = MPI.COMM_WORLD.Get_size()
        if size > 1:
            # under mpiexec the pool is the world's other ranks, whatever max_workers says:
            # one measurement, of size - 1 workers (compare `-n 2` with `-n 3`)
            t, _ = timed(lambda n: MPIPoolExecutor(), size - 1, runs)
            print(f"mpi4py MPIPoolExecutor   {runs} runs: {size - 1} worker(s) {t:6.1f} s (mpiexec -n {size})")
            return
    except ImportError:
        pass
    c1, c2 = ceiling(runs)
    print(f"{'no executor (ceiling)':24s} {runs} runs in 1 process {c1:6.1f} s, in each of 2 at once {c2:6.1f} s, "
          f"speed-up {2 * c1 / c2:4.2f}")
    reference = None
    for name, ex in executors.items():
        t1, p1 = timed(ex, 1, runs)
        t2, p2 = timed(ex, 2, runs)
        reference = reference or p1
        same = "same bits" if p1 == p2 == reference else "DIFFERENT RESULTS"
        print(f"{name:24s} {runs} runs: 1 worker {t1:6.1f} s, 2 workers {t2:6.1f} s, speed-up {t1 / t2:4.2f} ({same})")


if __name__ == "__main__":
    main()
