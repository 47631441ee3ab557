"""The exceptions of dimdem.

Every message is the command line's own one line: the file, the line and the key at fault when
they are known, and what is allowed.
"""

from __future__ import annotations

__all__ = ["DimdemError", "InputError", "RunError", "Interrupted", "BatchError", "WorkerDied"]


class DimdemError(Exception):
    """Base class of every error raised by dimdem."""


class InputError(DimdemError, ValueError):
    """Bad input: a malformed or meaningless scene, packing, checkpoint or argument.

    The command line exits with code 2 on the same input, printing the same message.

    Attributes:
        file: the file at fault (scene, packing, checkpoint; ``"<dict>"`` for a scene built
            from a dict), when there is one.
        line: its line (1-based), when known.
        key: the key at fault as shown (``[[stage]] #2 `strain_rate` ``), when known.
    """

    file: str | None = None
    line: int | None = None
    key: str | None = None
    status = "refused"
    exit_code = 2


class RunError(DimdemError):
    """A run that started and failed: a step the kernel refused, a stage whose step budget ran
    out, an output that could not be written.

    Attributes:
        status: the one word of ``summary.json`` (``"unstable"``, ``"failed"``, ``"budget"``,
            ``"io"``, ``"interrupted"``).
        exit_code: what ``dimdem run`` exits with on the same failure.
        result: the :class:`dimdem.Result` of what was computed up to the last good step (its
            history, summary and final packing), or ``None`` when the run failed before it
            stepped.
        checkpoint: the checkpoint written when the run was interrupted, if any.
    """

    status: str = "failed"
    exit_code: int = 1
    result = None
    checkpoint = None


class Interrupted(RunError, KeyboardInterrupt):
    """Ctrl-C during a run: the run stopped after its current step (status ``"interrupted"``);
    ``result`` holds everything up to that step. Also a ``KeyboardInterrupt``, so a script
    that does not catch it stops as on any Ctrl-C."""

    status = "interrupted"
    exit_code = 130


class WorkerDied(DimdemError):
    """A batch item whose worker process died (killed, out of memory, a crash) before it
    returned."""


class BatchError(DimdemError):
    """Some items of :func:`dimdem.map` failed; the others are kept.

    Attributes:
        results: one entry per item, in input order: the item's return value, or the exception
            it raised.
        failures: ``{index: exception}`` of the failed items.
    """

    def __init__(self, message: str, results: list, failures: dict):
        super().__init__(message)
        self.results = results
        self.failures = failures
