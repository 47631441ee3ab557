"""dimdem: the dimensionless discrete element method (Yousefi & Ng 2017) for periodic-cell
element tests on sphere packings, from Python.

    import dimdem
    scene = dimdem.Scene.load("scenes/default.toml")   # or Scene.from_toml(text), Scene.from_dict(d)
    res = dimdem.run(scene)                            # res.history["q_over_p"] -> ndarray
    res.summary["peak_q_over_p"], res.final_packing["position"], res.status
    dimdem.map(fn, items)                              # any concurrent.futures.Executor
    dimdem.units(density=2500, youngs=7e10, r_min=5e-4, strain_rate=0.1)

The runs are the command line's (``dimdem run``), bit for bit: the same scene gives the same
history, summary and, with ``out``, the same files.
"""

from __future__ import annotations

import os
import warnings as _warnings
from typing import Optional, Union

from ._dimdem import COLUMNS, Cell, Scene, __version__
from ._dimdem import run as _run
from ._dimdem import units
from .batch import default_workers, map
from .errors import BatchError, DimdemError, InputError, Interrupted, RunError, WorkerDied
from .result import Result
from .studies import advise, sweep

__all__ = [
    "COLUMNS", "Scene", "Cell", "Result", "run", "units", "map", "default_workers", "sweep", "advise",
    "DimdemError", "InputError", "RunError", "Interrupted", "BatchError", "WorkerDied",
    "__version__",
]

SceneLike = Union[Scene, str, "os.PathLike[str]"]


def run(scene: SceneLike, out: Optional[Union[str, "os.PathLike[str]"]] = None, *, progress: bool = False,
        checkpoint_every: Optional[int] = None, keep_checkpoints: int = 1, vtk_every: Optional[int] = None,
        vtk_unwrapped: bool = False, save_packing: bool = False, keep_state: bool = False) -> Result:
    """Runs a scene to its end, as ``dimdem run`` does, and returns its :class:`Result`.

    The run holds no lock on Python (the GIL is released), so threads and other runs go on
    beside it; Ctrl-C stops it after its current step and raises :class:`Interrupted`.

    Args:
        scene: a :class:`Scene`, or the path of a scene file.
        out: a directory to write every file ``dimdem run --out`` writes (history.csv,
            summary.json, final_packing.csv, the charts, and as asked VTK, checkpoints and
            packings), the same bytes; ``None`` (default) writes nothing.
        progress: draw a progress bar on stderr (lines every 5 s when stderr is not a terminal).
        checkpoint_every: with ``out``, a checkpoint every K steps (``--checkpoint-every``).
        keep_checkpoints: with ``out``, how many of the newest checkpoints are kept (default 1).
        vtk_every: with ``out``, VTK snapshots every K steps (overrides ``[output] vtk_every``).
        vtk_unwrapped: VTK positions continuous across the periodic boundary.
        save_packing: with ``out``, the packing at the end of every stage
            (``packing-stageK.csv`` and Yade's ``.txt``).
        keep_state: keep the whole end state in ``Result.snapshot`` (checkpoint bytes, a copy
            of the kernel's state), from which ``Cell.from_result`` continues.

    Raises:
        InputError: bad input (a ``ValueError``; exit code 2 on the command line).
        RunError: a refused step (``status`` ``"unstable"`` or ``"failed"``), an exhausted step
            budget (``"budget"``), an output that could not be written (``"io"``); its
            ``result`` holds the run up to its last good step.
        Interrupted: Ctrl-C (also a ``KeyboardInterrupt``).
    """
    if not isinstance(scene, Scene):
        scene = Scene.load(os.fspath(scene))
    if out is not None:
        out = os.fspath(out)
    res = _run(scene, out, progress, checkpoint_every, keep_checkpoints, vtk_every, vtk_unwrapped,
               save_packing, keep_state)
    for w in res.warnings:
        _warnings.warn(w, RuntimeWarning, stacklevel=2)
    return res
