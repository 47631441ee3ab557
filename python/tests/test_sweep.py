"""dimdem.sweep and dimdem.advise over executors give the command line's files, wall times
aside, whichever executor ran their runs."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

import dimdem
from conftest import SMALL


def rows_without_wall(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, name in enumerate(rows[0]) if "wall" not in name]
    assert len(keep) == len(rows[0]) - 1  # exactly the wall_s column is left out
    return [[r[i] for i in keep] for r in rows]


@pytest.fixture(scope="module")
def cli_sweep(tmp_path_factory, cli):
    out = tmp_path_factory.mktemp("cli-sweep")
    cli("sweep", SMALL, "--out", out, "--replicas", 2, "--jobs", 2)
    return out


def test_the_process_pool_sweep_is_the_command_lines(tmp_path, cli_sweep):
    got = dimdem.sweep(SMALL, tmp_path, replicas=2, max_workers=2)
    assert str(got["out"]) == str(tmp_path)
    want = rows_without_wall(cli_sweep / "sweep.csv")
    assert len(want) > 20
    assert rows_without_wall(tmp_path / "sweep.csv") == want
    assert (tmp_path / "speed_accuracy.svg").exists() and (tmp_path / "stability_map.svg").exists()


def test_a_dask_sweep_is_the_command_lines(tmp_path, cli_sweep):
    if os.environ.get("DIMDEM_TEST_NO_DASK") == "1":
        pytest.skip("DIMDEM_TEST_NO_DASK=1: Dask not tested")
    import distributed

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dimdem.sweep(SMALL, tmp_path, replicas=2, executor=client.get_executor())
    assert rows_without_wall(tmp_path / "sweep.csv") == rows_without_wall(cli_sweep / "sweep.csv")


def test_an_mpi_sweep_is_the_command_lines(tmp_path, cli_sweep):
    """mpi4py's MPIPoolExecutor under `mpiexec -n 3 python -m mpi4py.futures`: one manager, two
    workers (Open MPI from the Debian packages, mpi4py from PyPI)."""
    if os.environ.get("DIMDEM_TEST_NO_MPI") == "1":
        pytest.skip("DIMDEM_TEST_NO_MPI=1: MPI not tested")
    mpiexec = shutil.which("mpiexec")
    assert mpiexec, "mpiexec not found: install openmpi-bin (or set DIMDEM_TEST_NO_MPI=1)"
    script = tmp_path / "mpi_sweep.py"
    script.write_text(textwrap.dedent("""
        import sys
        from mpi4py.futures import MPIPoolExecutor
        import dimdem

        if __name__ == "__main__":
            with MPIPoolExecutor() as ex:
                dimdem.sweep(sys.argv[1], sys.argv[2], replicas=2, executor=ex)
    """))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    done = subprocess.run([mpiexec, "-n", "3", "--oversubscribe", sys.executable, "-m", "mpi4py.futures",
                           str(script), str(SMALL), str(tmp_path / "mpi")], env=env, capture_output=True,
                          text=True, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    assert rows_without_wall(tmp_path / "mpi" / "sweep.csv") == rows_without_wall(cli_sweep / "sweep.csv")


def without_wall(x):
    """Everything but the wall times and what is computed from them (the speed-ups)."""
    if isinstance(x, dict):
        return {k: without_wall(v) for k, v in x.items() if "wall" not in k and "speedup" not in k}
    if isinstance(x, list):
        return [without_wall(v) for v in x]
    return x


def test_advice_from_a_finished_sweep_is_the_command_lines(tmp_path, cli, cli_sweep):
    cli("advise", SMALL, "--from", cli_sweep, "--tolerance", 0.05, "--out", tmp_path / "cli", "--jobs", 2)
    got = dimdem.advise(SMALL, 0.05, tmp_path / "py", from_dir=cli_sweep, max_workers=2)
    want = json.loads((tmp_path / "cli" / "advice.json").read_text())
    assert without_wall({k: v for k, v in got.items() if k != "table"}) == without_wall(want)
    assert "table" in got and got["table"].strip()


def test_the_size_advice_over_a_process_pool_is_the_command_lines(tmp_path, cli):
    # every size's biases and scatters the same bits; which size is cheapest follows the wall
    # times, which are left out
    cli("advise", SMALL, "--sizes", "--replicas", 2, "--tolerance", 0.2, "--out", tmp_path / "cli", "--jobs", 2)
    got = dimdem.advise(SMALL, 0.2, tmp_path / "py", sizes=True, replicas=2, max_workers=2)
    want = json.loads((tmp_path / "cli" / "size_advice.json").read_text())
    strip = lambda a: [{k: v for k, v in row.items() if k not in ("wall_s", "total_s")} for row in a["sizes"]]
    assert strip(got) == strip(want) and len(want["sizes"]) == 5
    assert [row["factor"] for row in want["sizes"]] == [0.25, 0.5, 1.0, 2.0, 4.0]
    assert "size" in got["table"] and got["tolerance"] == 0.2


def test_a_sweep_of_some_knobs_is_the_command_lines(tmp_path, cli):
    # only the knobs named, beside the reference, its check and the scene's setting; the
    # dashpots at e = 0.1 are refused at this scene's step (their bound is lower) and are
    # kept as failed runs, as the command line keeps them
    knobs = ["damping_ratio", "restitution"]
    cli("sweep", SMALL, "--out", tmp_path / "cli", "--replicas", 1, "--knobs", ",".join(knobs), "--jobs", 2)
    dimdem.sweep(SMALL, tmp_path / "py", replicas=1, knobs=knobs, max_workers=2)
    want = rows_without_wall(tmp_path / "cli" / "sweep.csv")
    assert rows_without_wall(tmp_path / "py" / "sweep.csv") == want
    names = [r[0] for r in want[1:]]
    assert names == ["reference", "reference_check", "scene"] + ["damping_ratio"] * 6 + ["restitution"] * 3
    with pytest.raises(dimdem.InputError, match="knobs = bogus: not a knob"):
        dimdem.sweep(SMALL, tmp_path / "bad", replicas=1, knobs=["damping_ratio", "bogus"])


def test_bad_sweep_input_is_refused(tmp_path):
    with pytest.raises(dimdem.InputError, match="tolerance"):
        dimdem.advise(SMALL, -1.0, tmp_path)
    with pytest.raises(dimdem.InputError, match="replicas"):
        dimdem.sweep(SMALL, tmp_path, replicas=0)
