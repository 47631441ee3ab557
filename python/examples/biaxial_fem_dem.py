"""FEM×DEM: plane-strain biaxial compression of a dense specimen under a confining pressure
(Guo & Zhao 2014's 2D problem), a DEM cell at every Gauss point.

    python python/examples/biaxial_fem_dem.py [--nx 4 --ny 8] [--steps 10] [--workers 2] [--out DIR]

The specimen is W × 2W, its platens rough (no horizontal displacement at the top and bottom),
its sides under the cells' own confining stress; the top platen moves down in equal
increments. Every Gauss point starts from the same prepared cell (the scene's isotropic stage,
kept with ``keep_state=True``); one element near the left side gets a looser cell (the same
scene at a lower friction), an imperfection where a shear band can start. Writes into DIR:
``load_displacement.png`` (axial stress and volumetric strain against the axial strain),
``deformed.png`` (the mesh, displacements magnified, coloured by the deviatoric strain) and
``biaxial.vtu`` (meshio, for ParaView), and prints each load step's Newton iterations, DEM
steps per cell, wall time, and how it divides over the workers.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import dimdem
from dimdem.multiscale import Model

REPO = pathlib.Path(__file__).resolve().parents[2]
SAMPLE = REPO / "tests" / "vtk" / "scene.toml"     # 125 spheres: a cheap cell


def prepared(scene: dimdem.Scene, friction=None) -> bytes:
    """The snapshot of ``scene``'s isotropic stage, run to its end."""
    d = scene.to_dict()
    changes = {"stage": [d["stage"][0]]}
    if friction is not None:
        changes["material"] = {"friction": friction}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return dimdem.run(scene.replace(changes), keep_state=True).snapshot


def deviatoric(strain: np.ndarray) -> np.ndarray:
    """The deviatoric strain invariant sqrt(2/3 e:e) of (..., 3, 3) strains."""
    e = strain - np.trace(strain, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) / 3
    return np.sqrt(2.0 / 3.0 * np.sum(e * e, axis=(-2, -1)))


def build(nx: int, ny: int, scene: dimdem.Scene, rate: float, executor, imperfection: bool):
    from skfem import MeshQuad

    width, height = 1.0, 2.0
    mesh = MeshQuad.init_tensor(np.linspace(0, width, nx + 1), np.linspace(0, height, ny + 1))
    dense = prepared(scene)
    nqp = 4
    cells = [dense] * (mesh.nelements * nqp)
    if imperfection:
        loose = prepared(scene, friction=0.1)
        centres = mesh.p[:, mesh.t].mean(axis=1)
        weak = int(np.argmin((centres[0] - 0.5 * width / nx) ** 2 + (centres[1] - 0.35 * height) ** 2))
        cells[weak * nqp:(weak + 1) * nqp] = [loose] * nqp
    model = Model(mesh, cells, rate=rate, executor=executor)
    return model, width, height


def loading(model, width: float, height: float):
    """The biaxial test's loading of ``model`` (a ``width`` × ``height`` specimen): the cells'
    own lateral stress p0 as a confining pressure on the sides (its external forces), rough
    platens (the bottom held, the top held horizontally) and the top's vertical degrees of
    freedom, which the load steps move. Returns (p0, external forces, prescribed dofs, how
    many of them are held at zero, the top's vertical dofs)."""
    mesh, basis = model.mesh, model.basis
    p0 = -float(np.mean(model.stress[..., 0, 0]))          # the cells' own lateral stress
    sides = mesh.facets_satisfying(lambda x: np.isclose(x[0], 0) | np.isclose(x[0], width))
    f_conf = model.pressure(sides, p0)
    bottom = basis.get_dofs(lambda x: np.isclose(x[1], 0))
    top = basis.get_dofs(lambda x: np.isclose(x[1], height))
    top_y = top.nodal["u^2"]
    dofs = np.concatenate([bottom.all(), top.nodal["u^1"], top_y])
    return p0, f_conf, dofs, bottom.all().size + top.nodal["u^1"].size, top_y


def run(nx=4, ny=8, steps=10, strain=0.02, rate=2e-4, workers=2, out="fem_dem", imperfection=True,
        executor=None, scene=None):
    """Solves the problem; returns the model and the curve (axial strain, axial stress,
    volumetric strain) per load step."""
    scene = scene or dimdem.Scene.load(SAMPLE)
    own = executor is None and workers > 1
    if own:
        executor = ProcessPoolExecutor(max_workers=workers)
    try:
        model, width, height = build(nx, ny, scene, rate, executor, imperfection)
        mesh, basis = model.mesh, model.basis
        p0, f_conf, dofs, held, top_y = loading(model, width, height)
        curve = [(0.0, p0, 0.0)]
        area0 = width * height
        print(f"{mesh.nelements} elements x 4 Gauss points = {len(model.snapshots)} cells, "
              f"confining stress {p0:.4e} E, {steps} load steps to eps_a = {strain}")
        for k in range(1, steps + 1):
            delta = -strain * height * k / steps
            values = np.concatenate([np.zeros(held), np.full(top_y.size, delta)])
            t0 = time.perf_counter()
            report = model.solve(dofs, values, external=f_conf)
            wall = time.perf_counter() - t0
            # the platen's force per unit width (compression positive) and the area change
            axial = -float(np.sum(report.reaction[-top_y.size:])) / width
            ux, uy = model.u[basis.nodal_dofs[0]], model.u[basis.nodal_dofs[1]]
            area = _area(mesh.p + np.vstack([ux, uy]), mesh.t)
            curve.append((strain * k / steps, axial, 1.0 - area / area0))
            dem = sum(report.dem_seconds)
            print(f"  {report.summary()}; DEM work / wall = {dem / wall:.2f} on "
                  f"{workers if executor is not None else 1} worker(s)")
        if out:
            outputs(model, np.array(curve), pathlib.Path(out))
        return model, np.array(curve)
    finally:
        if own:
            executor.shutdown()


def _area(p: np.ndarray, t: np.ndarray) -> float:
    """The area of the quadrilaterals ``t`` (counter-clockwise corners) at the points ``p``."""
    x, y = p[0, t], p[1, t]
    return float(np.sum(np.abs(0.5 * np.sum(x * np.roll(y, -1, axis=0) - np.roll(x, -1, axis=0) * y, axis=0))))


def outputs(model: Model, curve: np.ndarray, out: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import meshio
    from matplotlib.collections import PolyCollection

    out.mkdir(parents=True, exist_ok=True)
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(5, 6))
    a.plot(curve[:, 0], curve[:, 1], "o-")
    a.set_ylabel("platen stress (E)")
    b.plot(curve[:, 0], curve[:, 2], "o-")
    b.set_ylabel("volumetric strain (compression +)")
    b.set_xlabel("axial strain")
    fig.tight_layout()
    fig.savefig(out / "load_displacement.png", dpi=100)
    plt.close(fig)

    mesh, basis = model.mesh, model.basis
    u = np.vstack([model.u[basis.nodal_dofs[0]], model.u[basis.nodal_dofs[1]]])
    dev = deviatoric(model.strain).mean(axis=1)            # per element: the mean of its points
    scale = 0.1 * (mesh.p[1].max() - mesh.p[1].min()) / max(np.abs(u).max(), 1e-300)
    p = mesh.p + scale * u
    fig, ax = plt.subplots(figsize=(5, 6))
    coll = PolyCollection([p[:, e].T for e in mesh.t.T], array=dev, cmap="viridis", edgecolors="k")
    ax.add_collection(coll)
    ax.autoscale()
    ax.set_aspect("equal")
    fig.colorbar(coll, ax=ax, label="deviatoric strain")
    ax.set_title(f"displacements x {scale:.0f}")
    fig.savefig(out / "deformed.png", dpi=100)
    plt.close(fig)

    points = np.vstack([mesh.p, np.zeros(mesh.p.shape[1])]).T
    stress = model.stress.mean(axis=1)
    meshio.write(out / "biaxial.vtu", meshio.Mesh(
        points, [("quad", mesh.t.T)],
        point_data={"displacement": np.vstack([u, np.zeros(u.shape[1])]).T},
        cell_data={"deviatoric_strain": [dev], "stress_xx": [stress[:, 0, 0]],
                   "stress_yy": [stress[:, 1, 1]], "stress_xy": [stress[:, 0, 1]]}))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=4)
    ap.add_argument("--ny", type=int, default=8)
    ap.add_argument("--steps", type=int, default=10, help="load steps")
    ap.add_argument("--strain", type=float, default=0.02, help="axial strain at the end")
    ap.add_argument("--rate", type=float, default=2e-4, help="the cells' strain rate (1/T0)")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--out", default="fem_dem")
    ap.add_argument("--no-imperfection", action="store_true")
    a = ap.parse_args(argv)
    run(a.nx, a.ny, a.steps, a.strain, a.rate, a.workers, a.out, not a.no_imperfection)
    print(f"pictures and VTK in {a.out}/")


if __name__ == "__main__":
    main()
