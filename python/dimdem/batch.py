"""Batches of runs on an existing executor: ``dimdem.map``.

dimdem brings no scheduler of its own. Any ``concurrent.futures.Executor`` runs a batch: by
default a ``ProcessPoolExecutor`` of the machine's cores; on a cluster Dask's
``Client.get_executor()`` (with dask-jobqueue on SLURM, PBS, ...) or mpi4py's
``MPIPoolExecutor``. A run's bits do not depend on which process or machine ran it.
"""

from __future__ import annotations

import os
from concurrent.futures import Executor, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterable, TypeVar

from .errors import BatchError, WorkerDied

__all__ = ["map", "default_workers"]

T = TypeVar("T")


def default_workers() -> int:
    """The cores this process may run on (``os.sched_getaffinity`` where it exists)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def map(fn: Callable[[Any], T], items: Iterable[Any], executor: Executor | None = None, *,
        max_workers: int | None = None, errors: str = "raise") -> list:
    """Runs ``fn(item)`` for every item on ``executor`` and returns the results in input order.

    Args:
        fn: a picklable function (defined at the top level of a module: a process pool sends
            it to its workers by name).
        items: the arguments, one call each (a ``dimdem.Scene`` pickles as its text).
        executor: any ``concurrent.futures.Executor``; ``None`` makes a ``ProcessPoolExecutor``
            of ``max_workers`` processes (default: the cores, :func:`default_workers`) for this
            batch and shuts it down at the end. An executor passed in is left running.
        max_workers: processes of the default pool (ignored with ``executor``).
        errors: ``"raise"`` (default): when any item failed, raise :class:`dimdem.BatchError`
            once every item is done, carrying every result and every failure; ``"return"``:
            return the list with each failed item's exception in its place.

    A failed item does not lose the others. When a worker of the default pool dies (killed,
    out of memory), the pool is broken for every item it held: those items are run again, each
    in a process of its own, so only the item whose process dies again fails, with
    :class:`dimdem.WorkerDied`.
    """
    if errors not in ("raise", "return"):
        raise ValueError(f"errors = {errors!r}: allowed \"raise\" or \"return\"")
    items = list(items)
    workers = max_workers or default_workers()
    if max_workers is not None and max_workers < 1:
        raise ValueError(f"max_workers = {max_workers}: must be at least 1")
    if executor is None:
        with ProcessPoolExecutor(max_workers=min(workers, max(len(items), 1))) as pool:
            results, broken = _collect(pool, fn, items, range(len(items)))
        for start in range(0, len(broken), workers):
            _alone(fn, items, broken[start:start + workers], results)
    else:
        results, broken = _collect(executor, fn, items, range(len(items)))
        for i in broken:
            results[i] = WorkerDied(f"item {i}: the executor's worker died: {results[i]}")
    failures = {i: r for i, r in enumerate(results) if isinstance(r, BaseException)}
    if failures and errors == "raise":
        first = min(failures)
        raise BatchError(f"{len(failures)} of {len(items)} items failed; item {first}: "
                         f"{type(failures[first]).__name__}: {failures[first]}", results, failures)
    return results


def _collect(executor: Executor, fn, items: list, indices) -> tuple[list, list]:
    """Submits ``fn(items[i])`` for each index; every result or exception in its slot, and
    the indices whose process pool broke under them."""
    results: list = [None] * len(items)
    futures = {i: executor.submit(fn, items[i]) for i in indices}
    broken = []
    for i, f in futures.items():
        try:
            results[i] = f.result()
        except BrokenProcessPool as e:
            results[i] = e
            broken.append(i)
        except Exception as e:  # noqa: BLE001 - every failure is the item's result
            results[i] = e
    return results, broken


def _alone(fn, items: list, indices: list, results: list) -> None:
    """Runs each of ``indices`` in a process of its own (at once): a worker that dies again
    fails only its own item."""
    pools = {i: ProcessPoolExecutor(max_workers=1) for i in indices}
    try:
        futures = {i: pools[i].submit(fn, items[i]) for i in indices}
        for i, f in futures.items():
            try:
                results[i] = f.result()
            except BrokenProcessPool as e:
                results[i] = WorkerDied(f"item {i}: its worker process died ({e})")
            except Exception as e:  # noqa: BLE001
                results[i] = e
    finally:
        for p in pools.values():
            p.shutdown(wait=True)
