"""dimdem.multiscale: the FE model's Gauss points are the cells (bits), its reactions are the
cells' stresses integrated, symmetric problems stay symmetric, the executors give the same
displacements, and a failed cell loses nothing converged."""

from __future__ import annotations

import os
import pathlib
import pickle
import shutil
import subprocess
import sys
import textwrap
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import dimdem
from conftest import SMALL
from dimdem.multiscale import CellFailed, Increment, Model, respond

skfem = pytest.importorskip("skfem", reason="scikit-fem is one of the package's test requirements")
from skfem import MeshQuad  # noqa: E402

SCENE = dimdem.Scene.load(SMALL)
ISOTROPIC = SCENE.to_dict()["stage"][0]
RATE = 1e-3


def prepared(**numerics) -> bytes:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        changes = {"stage": [ISOTROPIC]}
        if numerics:
            changes["numerics"] = numerics
        return dimdem.run(SCENE.replace(changes), keep_state=True).snapshot


@pytest.fixture(scope="module")
def sample() -> bytes:
    return prepared()


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def affine(model: Model, h) -> np.ndarray:
    """The nodal displacements u = H·X."""
    u = np.zeros(model.basis.N)
    x = model.mesh.p
    for i in range(2):
        u[model.basis.nodal_dofs[i]] = h[i][0] * x[0] + h[i][1] * x[1]
    return u


def test_one_element_under_homogeneous_deformation_is_its_cells(sample):
    mesh = MeshQuad.init_tensor(np.array([0.0, 1.5]), np.array([0.0, 1.0]))
    model = Model(mesh, sample, rate=RATE)
    dofs = np.arange(model.basis.N)                     # every node prescribed: no iteration
    h = [[2e-4, 5e-5], [-3e-5, -6e-4]]
    report = model.solve(dofs, affine(model, h)[dofs])
    assert report.converged and report.iterations == 1
    # each Gauss point's stress is the stress of one cell driven by that point's increment
    grads = model.grad.copy()
    assert np.allclose(grads[:, :2, :2], h, rtol=1e-12, atol=1e-18) and not grads[:, 2].any()
    for g, grad in enumerate(grads):
        alone = respond(Increment(sample, tuple(map(tuple, grad)), RATE))
        assert (bits(model.cell_stress[g]) == bits(alone.stress)).all(), g
        assert model.snapshots[g] == alone.snapshot
    # the top edge's reaction is the stress integrated over it: W·mean(σ_yy) (round-off of a
    # sum of four products)
    top = model.basis.get_dofs(lambda x: np.isclose(x[1], 1.0)).nodal["u^2"]
    f = report.reaction[np.searchsorted(dofs, top)]
    want = 1.5 * model.stress[..., 1, 1].mean()
    assert abs(f.sum() - want) <= 1e-13 * abs(want)
    # a second step continues from the converged cells: the same as one cell driven twice
    h2 = [[3e-4, 5e-5], [-3e-5, -1.2e-3]]
    model.solve(dofs, affine(model, h2)[dofs])
    again = respond(Increment(alone.snapshot, tuple(map(tuple, model.grad[-1] - grads[-1])), RATE))
    assert (bits(model.cell_stress[-1]) == bits(again.stress)).all()


def test_a_symmetric_problem_is_solved_symmetrically(sample):
    # two elements side by side, mirrored about x = 1, the sides pushed in by the same amount
    # and the top and bottom held vertically, the middle nodes free. The cells are identical but
    # not isotropic (a 125-sphere packing carries shear stresses of a few per cent of p), so
    # the solution is symmetric only to what that anisotropy leaves: the FE side must add no
    # asymmetry of its own. Mirror points get mirrored increments (bits), and the forces on
    # the two sides balance to the tolerance.
    mesh = MeshQuad.init_tensor(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0]))
    model = Model(mesh, sample, rate=RATE)
    b = model.basis
    sides = b.get_dofs(lambda x: np.isclose(x[0], 0.0) | np.isclose(x[0], 2.0)).nodal["u^1"]
    ys = b.nodal_dofs[1]
    dofs = np.concatenate([sides, ys])
    a = 1e-4
    x_of = dict(zip(b.nodal_dofs[0], mesh.p[0]))
    values = np.concatenate([[a * (1.0 - x_of[d]) for d in sides], np.zeros(ys.size)])
    u = np.zeros(b.N)
    u[dofs] = values
    g = model._gradients(u).reshape(2, -1, 3, 3)
    ref = b.X
    mirror = [int(np.argmin(np.abs(ref[0] + ref[0][q]) + np.abs(ref[1] - ref[1][q]))) for q in range(ref.shape[1])]
    flip = np.diag([-1.0, 1.0, 1.0])
    for q, m in enumerate(mirror):
        assert (bits(g[1][m]) == bits(flip @ g[0][q] @ flip)).all(), (q, m)
    report = model.solve(dofs, values)
    f = report.reaction[: sides.size]
    left = np.array([np.isclose(x_of[d], 0.0) for d in sides])
    assert abs(f[left].sum() + f[~left].sum()) <= 1e-2 * abs(f[left].sum())


def small_problem(executor) -> np.ndarray:
    """A 1×2 mesh under a confining pressure, its top moved down twice: the displacements."""
    mesh = MeshQuad.init_tensor(np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0]))
    model = Model(mesh, SAMPLE_CACHE["dense"], rate=RATE, executor=executor)
    b = model.basis
    p0 = -float(model.stress[..., 0, 0].mean())
    f = model.pressure(mesh.facets_satisfying(lambda x: np.isclose(x[0], 0) | np.isclose(x[0], 1)), p0)
    bottom = b.get_dofs(lambda x: np.isclose(x[1], 0.0)).all()
    top = b.get_dofs(lambda x: np.isclose(x[1], 2.0))
    dofs = np.concatenate([bottom, top.nodal["u^1"], top.nodal["u^2"]])
    for k in (1, 2):
        values = np.concatenate([np.zeros(bottom.size + top.nodal["u^1"].size), np.full(top.nodal["u^2"].size, -2e-3 * k)])
        report = model.solve(dofs, values, external=f)
        assert report.converged and report.iterations > 1
    return model.u


SAMPLE_CACHE: dict = {}


@pytest.fixture(scope="module")
def serial(sample):
    SAMPLE_CACHE["dense"] = sample
    return small_problem(None)


def test_threads_and_processes_give_the_same_displacements(serial):
    with ThreadPoolExecutor(max_workers=2) as ex:
        assert (bits(small_problem(ex)) == bits(serial)).all()
    with ProcessPoolExecutor(max_workers=2) as ex:
        assert (bits(small_problem(ex)) == bits(serial)).all()


def test_dask_gives_the_same_displacements(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert (bits(small_problem(client.get_executor())) == bits(serial)).all()


def test_mpi_gives_the_same_displacements(tmp_path, serial):
    if os.environ.get("DIMDEM_TEST_NO_MPI") == "1":
        pytest.skip("DIMDEM_TEST_NO_MPI=1: MPI not tested")
    mpiexec = shutil.which("mpiexec")
    assert mpiexec, "mpiexec not found: install openmpi-bin (or set DIMDEM_TEST_NO_MPI=1)"
    (tmp_path / "sample.bin").write_bytes(SAMPLE_CACHE["dense"])
    script = tmp_path / "mpi_fem.py"
    script.write_text(textwrap.dedent(f"""
        import sys, pathlib
        sys.path.insert(0, {str(pathlib.Path(__file__).parent)!r})
        from mpi4py.futures import MPIPoolExecutor
        import test_multiscale as t

        if __name__ == "__main__":
            t.SAMPLE_CACHE["dense"] = pathlib.Path(sys.argv[1]).read_bytes()
            with MPIPoolExecutor() as ex:
                pathlib.Path(sys.argv[2]).write_bytes(t.small_problem(ex).tobytes())
    """))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    done = subprocess.run([mpiexec, "-n", "3", "--oversubscribe", sys.executable, "-m", "mpi4py.futures",
                           str(script), str(tmp_path / "sample.bin"), str(tmp_path / "u.bin")],
                          env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / "u.bin").read_bytes() == serial.tobytes()


def test_a_failed_cell_is_named_and_loses_nothing_converged(sample):
    # the second element's cells step at 0.9 of the paper's step: a 10 % compression at a fast
    # rate stiffens their contacts past the bound (refused, "unstable"); 3 % does not
    edge = prepared(dt_over_dt_c=0.9)
    mesh = MeshQuad.init_tensor(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0]))
    model = Model(mesh, [sample] * 4 + [edge] * 4, rate=1e-2)
    dofs = np.arange(model.basis.N)
    model.solve(dofs, affine(model, [[0.0, 0.0], [0.0, -0.01]])[dofs])
    before = (model.u.copy(), list(model.snapshots), model.cell_stress.copy(), model.load_steps)
    with pytest.raises(CellFailed) as failed:
        model.solve(dofs, affine(model, [[0.0, 0.0], [0.0, -0.11]])[dofs])
    e = failed.value
    assert (e.element, e.load_step, e.iteration) == (1, 1, 0) and 0 <= e.point < 4
    assert isinstance(e.cause, dimdem.RunError) and e.cause.status == "unstable"
    assert f"element 1, Gauss point {e.point}" in str(e)
    assert (bits(model.u) == bits(before[0])).all() and model.snapshots == before[1]
    assert (bits(model.cell_stress) == bits(before[2])).all() and model.load_steps == before[3]
    # retried with a smaller increment, it goes on from the converged step
    report = model.solve(dofs, affine(model, [[0.0, 0.0], [0.0, -0.03]])[dofs])
    assert report.converged and model.load_steps == 2


def test_bad_model_input_is_refused(sample):
    mesh = MeshQuad.init_tensor(np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    with pytest.raises(dimdem.InputError, match="rate"):
        Model(mesh, sample, rate=-1.0)
    with pytest.raises(dimdem.InputError, match="3 snapshots for 4 Gauss points"):
        Model(mesh, [sample] * 3)
    assert pickle.loads(pickle.dumps(Increment(sample, ((0.0,) * 3,) * 3, RATE))).snapshot == sample
