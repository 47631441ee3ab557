"""The result of a run: history, summary, final packing, status."""

from __future__ import annotations

import json
from typing import Any, Optional

import numpy as np

__all__ = ["Result"]


class Result:
    """What a run computed, in memory.

    Attributes:
        history: ``{column: ndarray}``, one entry per column of ``history.csv`` in its order
            (``kind`` as an array of strings, every other column float64), one element per
            history row. Units as ``history.csv``: dimensionless (the paper's L0, T0, E), or SI
            where the column name says so.
        summary: the dict of ``summary.json`` (the same keys and values).
        final_packing: ``{"position", "velocity", "spin"}`` (N×3), ``"radius"`` (N),
            ``"cell"`` (3) and ``"matrix"`` (3×3 rows, ``None`` for a box): the spheres at the
            end, dimensionless (L0, L0/T0, 1/T0), as ``final_packing.csv``.
        warnings: the warnings of the run, one line each (also issued as ``RuntimeWarning``).
        out: the directory the run's files were written to, or ``None``.
        snapshot: with ``dimdem.run(..., keep_state=True)``, the whole state at the end (or at
            the last good step), contacts and their histories included, as checkpoint bytes:
            ``dimdem.Cell.from_result(res)`` continues from it bit for bit; else ``None``.
    """

    def __init__(self, history: dict, kinds: list, summary: str, final_packing: dict,
                 warnings: list, out: Any = None, snapshot: Optional[bytes] = None):
        from ._dimdem import COLUMNS

        columns = dict(history, kind=np.array(kinds, dtype=str))
        self.history: dict[str, np.ndarray] = {name: columns[name] for name in COLUMNS}
        self.summary: dict = json.loads(summary)
        self.final_packing: dict = final_packing
        self.warnings: list[str] = list(warnings)
        self.out = out
        self.snapshot: Optional[bytes] = snapshot

    @property
    def status(self) -> str:
        """``"ok"``, or how the run failed in one word (``summary.json``'s ``status``)."""
        return self.summary["status"]

    @property
    def steps(self) -> int:
        """Steps taken in all."""
        return self.summary["steps"]

    def to_pandas(self):
        """The history as a ``pandas.DataFrame`` (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.history)

    def __repr__(self) -> str:
        peak = self.summary.get("peak_q_over_p")
        return (f"dimdem.Result(status={self.status!r}, steps={self.steps}, rows={len(self.history['step'])}, "
                f"peak_q_over_p={peak!r})")

