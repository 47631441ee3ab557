"""``dimdem.sweep`` and ``dimdem.advise`` over an executor: the command line's planning and
reduction (Rust), every run handed to :func:`dimdem.map`, so a process pool, a Dask cluster or
an MPI pool runs them. ``sweep.csv``, ``advice.json`` and ``advice.toml`` are the command line's,
byte for byte but for the wall-time fields, whichever executor and however many workers ran
them. ``out`` must be a directory every worker can write to (a shared file system on a
cluster): each run writes its outputs and its record there, and the shear runs start from the
packings the preparations saved.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import Executor
from typing import Optional, Sequence, Union

from . import _dimdem
from .batch import map

__all__ = ["sweep", "advise"]


def _run_task(task: str) -> str:
    """One run of a sweep, on whichever worker the executor chose (picklable by name)."""
    return _dimdem.run_task(task)


def _runner(executor: Optional[Executor], max_workers: Optional[int]):
    def run_batch(tasks: list) -> list:
        return map(_run_task, tasks, executor, max_workers=max_workers, errors="return")
    return run_batch


def _scene(scene) -> _dimdem.Scene:
    return scene if isinstance(scene, _dimdem.Scene) else _dimdem.Scene.load(os.fspath(scene))


def sweep(scene, out: Union[str, "os.PathLike[str]"], *, replicas: Optional[int] = None,
          knobs: Optional[Sequence[str]] = None, executor: Optional[Executor] = None,
          max_workers: Optional[int] = None) -> dict:
    """``dimdem sweep``: every knob that trades accuracy for speed, alone, on ``replicas``
    packings (default 4 up to 2,000 spheres, else 2; 1 for a packing file), against the
    quasi-static reference; ``sweep.csv``, ``speed_accuracy.svg`` and ``stability_map.svg`` in
    ``out``. ``knobs`` (``dimdem sweep --knobs``): only these, e.g. ``["damping_ratio",
    "local_damping", "restitution", "ramp_strain"]`` (or that list comma-separated), beside the reference, its check and the
    scene's setting (default all). Its runs go to ``executor`` (default: a process pool of
    ``max_workers``, the cores). Returns ``{"out", "warnings", "noise_floor"}``; the rows are
    in ``out/sweep.csv``.
    """
    # (one string is taken as the command line's comma-separated list)
    joined = knobs if knobs is None or isinstance(knobs, str) else ",".join(knobs)
    return _dimdem.sweep(_scene(scene), os.fspath(out), _runner(executor, max_workers), replicas=replicas,
                         knobs=joined)


def advise(scene, tolerance: float, out: Union[str, "os.PathLike[str]"], *, replicas: Optional[int] = None,
           executor: Optional[Executor] = None, max_workers: Optional[int] = None,
           from_dir: Optional[Union[str, "os.PathLike[str]"]] = None, sizes: bool = False) -> dict:
    """``dimdem advise``: the cheapest settings whose q/p stays within ``tolerance`` of the
    quasi-static answer (after a sweep, or from the finished sweep in ``from_dir``), verified on
    the replicas; ``advice.toml`` and ``advice.json`` in ``out``. Its runs go to ``executor`` as
    for :func:`sweep`. Returns the dict of ``advice.json`` with ``"table"``, the command
    line's printed table.

    With ``sizes=True`` (``dimdem advise --sizes``) it advises the sample size instead: the
    scene run whole at N/4, N/2, N, 2N and 4N spheres (``replicas`` each, default 8), each
    size's bias against 4N and its scatter, and the size and replicas of least total cost
    within ``tolerance``; returns the dict of ``size_advice.json`` with ``"table"``."""
    done = _dimdem.advise(_scene(scene), tolerance, os.fspath(out), _runner(executor, max_workers),
                          replicas=replicas, from_dir=None if from_dir is None else os.fspath(from_dir),
                          sizes=sizes)
    with open(os.path.join(done["out"], "size_advice.json" if sizes else "advice.json")) as f:
        advice = json.load(f)
    advice["table"] = done["table"]
    return advice
