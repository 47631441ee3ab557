"""Ctrl-C stops a run after its current step: dimdem.Interrupted (a KeyboardInterrupt) with
the history up to that step, and the checkpoint to resume from."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

from conftest import SMALL


def interrupted(script: str, timeout: float) -> str:
    """Runs ``script`` in a Python of its own, sends it SIGINT 1.5 s after it prints
    "started", and returns what it printed after; it must exit 0."""
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "started"
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, out + err
    return out


def test_ctrl_c_stops_the_run_and_keeps_its_history(tmp_path):
    script = textwrap.dedent(f"""
        import sys, dimdem
        print("started", flush=True)
        try:
            dimdem.run(dimdem.Scene.default(), out={str(tmp_path / 'out')!r})
        except dimdem.Interrupted as e:
            assert isinstance(e, KeyboardInterrupt) and e.exit_code == 130
            h = e.result.history
            print(e.status, len(h["step"]), int(h["step"][-1]), e.result.summary["status"], e.checkpoint is not None)
            sys.exit(0)
        print("not interrupted")
        sys.exit(1)
    """)
    out = interrupted(script, timeout=60)
    status, rows, last_step, summary_status, checkpoint = out.split()
    assert status == "interrupted" and summary_status == "interrupted" and checkpoint == "True"
    assert int(rows) > 0 and 0 < int(last_step) < 16929
    # the files of the interrupted run are on disk, as the command line leaves them
    assert (tmp_path / "out" / "history.csv").read_text().count("\n") == int(rows) + 1
    assert list((tmp_path / "out").glob("checkpoint-*.bin"))


def test_ctrl_c_stops_a_cells_deform_after_its_step(tmp_path):
    # the interrupted cell is where the steps it took leave it: the same bits as a cell
    # deformed by that many steps in one call, and it goes on deforming
    script = textwrap.dedent(f"""
        import sys, dimdem
        scene = dimdem.Scene.load({str(SMALL)!r})
        L = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]   # held as it is: a relaxation of any length
        cell = dimdem.Cell.from_scene(scene)
        print("started", flush=True)
        try:
            cell.deform(L, steps=10**9)
        except dimdem.Interrupted as e:
            assert isinstance(e, KeyboardInterrupt) and e.status == "interrupted"
            n = cell.steps
            other = dimdem.Cell.from_scene(scene)
            other.deform(L, steps=n)
            same = other.snapshot() == cell.snapshot()
            print(n, same, cell.deform(L, steps=5))
            sys.exit(0)
        print("not interrupted")
        sys.exit(1)
    """)
    out = interrupted(script, timeout=120)
    steps, same, more = out.split()
    assert 0 < int(steps) < 10**9 and same == "True" and more == "5"
