"""dimdem.map: batches on an existing executor, results in input order and the same bits
whichever executor ran them; a failed item, or a worker that dies, loses nothing else."""

from __future__ import annotations

import os
import signal
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import dimdem
from conftest import SMALL

ISOTROPIC = [{"kind": "isotropic", "stress": 1e-4, "strain_rate": 2e-3, "ufr_below": 0.05}]


def scenes(n):
    base = dimdem.Scene.load(SMALL)
    return [base.replace({"particles": {"seed": 1 + k}, "stage": ISOTROPIC}) for k in range(n)]


def final_p(scene):
    """A picklable batch function: the run's p history (its bits) and its seed."""
    res = dimdem.run(scene)
    return scene.to_dict()["particles"]["seed"], res.history["p"]


def fails_on_two(scene):
    seed, p = final_p(scene)
    if seed == 2:
        raise RuntimeError("item with seed 2 refused")
    return seed, p


def dies_on_two(scene):
    if scene.to_dict()["particles"]["seed"] == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return final_p(scene)


def bits(p):
    return np.asarray(p).view(np.uint64).tolist()


@pytest.fixture(scope="module")
def serial():
    return [final_p(s) for s in scenes(4)]


def test_the_process_pool_gives_the_serial_bits_in_input_order(serial):
    got = dimdem.map(final_p, scenes(4), max_workers=2)
    assert [g[0] for g in got] == [1, 2, 3, 4]
    assert [bits(g[1]) for g in got] == [bits(s[1]) for s in serial]
    # distinct seeds are distinct runs: the comparison above could fail
    assert bits(serial[0][1]) != bits(serial[1][1])


def test_threads_run_side_by_side_with_the_same_bits(serial):
    with ThreadPoolExecutor(max_workers=2) as pool:
        got = dimdem.map(final_p, scenes(4), executor=pool)
    assert [bits(g[1]) for g in got] == [bits(s[1]) for s in serial]


def test_a_failed_item_keeps_the_others(serial):
    with pytest.raises(dimdem.BatchError) as caught:
        dimdem.map(fails_on_two, scenes(4), max_workers=2)
    e = caught.value
    assert list(e.failures) == [1] and isinstance(e.failures[1], RuntimeError)
    assert [bits(e.results[i][1]) for i in (0, 2, 3)] == [bits(serial[i][1]) for i in (0, 2, 3)]
    returned = dimdem.map(fails_on_two, scenes(4), max_workers=2, errors="return")
    assert isinstance(returned[1], RuntimeError) and returned[0][0] == 1


def test_a_worker_that_dies_fails_its_item_only(serial):
    got = dimdem.map(dies_on_two, scenes(4), max_workers=2, errors="return")
    assert isinstance(got[1], dimdem.WorkerDied), got[1]
    assert [bits(got[i][1]) for i in (0, 2, 3)] == [bits(serial[i][1]) for i in (0, 2, 3)]


def test_dask_gives_the_same_bits(serial):
    if os.environ.get("DIMDEM_TEST_NO_DASK") == "1":
        pytest.skip("DIMDEM_TEST_NO_DASK=1: Dask not tested")
    import distributed

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        got = dimdem.map(final_p, scenes(4), executor=client.get_executor())
    assert [bits(g[1]) for g in got] == [bits(s[1]) for s in serial]


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="errors"):
        dimdem.map(final_p, [], errors="ignore")
    with pytest.raises(ValueError, match="max_workers"):
        dimdem.map(final_p, [], max_workers=0)
    assert dimdem.map(final_p, []) == []
