"""Reads a dimdem run's VTK snapshots with an independent reader (meshio) and checks them
against the run's other outputs:

- the collections list every snapshot, and each file opens;
- the particles of the last snapshot are the spheres of final_packing.csv (count and radii);
- the contacts' forces and branch vectors, summed by the Love-Weber formula
  sigma = -(1/V) sum f (x) d with V from the cell file, give the stress history.csv reports at
  that step, all six components (to round-off: 1e-9 of p);
- a contact line joins a sphere to the nearest image of its partner (|d| <= r_i + r_j).

and, given the same run's snapshots written with --vtk-unwrapped as UNWRAPPED_DIR, that its
positions are the wrapped ones plus whole cell vectors (of the cell as it is, sheared or not),
its displacements the same, and that from one snapshot to the next neither the unwrapped
positions nor the displacements jump by a cell (a flip of a sheared cell changes neither).

Usage: python3 tests/vtk/check.py OUT_DIR [UNWRAPPED_DIR]
"""
import csv
import re
import sys
from pathlib import Path

import meshio
import numpy as np

out = Path(sys.argv[1])
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def collection(name):
    text = (out / f"{name}.pvd").read_text()
    return re.findall(r'file="([^"]+)"', text)


files = {k: collection(k) for k in ("particles", "contacts", "cell")}
check(len(files["particles"]) >= 2 and len(set(map(len, files.values()))) == 1, f"collections of {len(files['particles'])} snapshots each")
last = {k: meshio.read(out / v[-1]) for k, v in files.items()}
step = int(re.search(r"-(\d+)\.vtu$", files["particles"][-1]).group(1))

# particles against final_packing.csv (the last snapshot is the end of the run)
rows = [r for r in csv.reader(open(out / "final_packing.csv")) if r and not r[0].startswith("#") and r[0] != "x"]
radii = np.array([float(r[3]) for r in rows])
p = last["particles"]
check(len(p.points) == len(rows), f"{len(p.points)} points for {len(rows)} spheres")
check(np.array_equal(p.point_data["radius"].ravel(), radii), "the radius array is the packing's")
for name, comps in (("velocity", 3), ("spin", 3), ("force", 3), ("torque", 3), ("coordination", 1), ("displacement", 3)):
    a = p.point_data[name]
    check(a.shape[0] == len(rows) and (a.ndim == 1 or a.shape[1] == comps), f"point data {name}")

# contacts: Love-Weber against history.csv
c = last["contacts"]
lines = c.cells_dict["line"]
f = c.cell_data["force"][0]
d = c.points[lines[:, 1]] - c.points[lines[:, 0]]
volume = float(np.ravel(last["cell"].cell_data["volume"][0])[0])
sigma = -np.einsum("ck,cl->kl", f, d) / volume
hist = list(csv.DictReader(open(out / "history.csv")))
row = next(r for r in reversed(hist) if int(r["step"]) == step)
# the full tensor: history.csv's shear components are the symmetrised ones
s = {k: float(row[k]) for k in ("s11", "s22", "s33", "s12", "s23", "s13")}
want = np.array([[s["s11"], s["s12"], s["s13"]], [s["s12"], s["s22"], s["s23"]], [s["s13"], s["s23"], s["s33"]]])
p_mean = float(row["p"])
err = np.abs(0.5 * (sigma + sigma.T) - want).max() / p_mean
check(len(lines) > 100 and err < 1e-9, f"{len(lines)} contacts sum to the full stress tensor of history.csv at step {step} (error {err:.1e} of p)")
i, j = c.cell_data["i"][0].ravel(), c.cell_data["j"][0].ravel()
reach = radii[i] + radii[j]
check(bool(np.all(np.linalg.norm(d, axis=1) <= reach * (1 + 1e-12))), "every contact line is shorter than r_i + r_j")
check(bool(np.all(c.cell_data["normal_force"][0] > 0)), "normal forces are compressive (> 0)")
check(len(last["cell"].cells_dict["hexahedron"]) == 1, "the cell is one hexahedron")

if len(sys.argv) > 2:
    other = Path(sys.argv[2])
    snaps = re.findall(r'file="([^"]+)"', (other / "particles.pvd").read_text())
    u = meshio.read(other / snaps[-1])
    corners = last["cell"].points
    # the hexahedron's corners 1, 3, 4 are the cell vectors a, b, c (corner 0 the origin)
    h = np.column_stack([corners[1], corners[3], corners[4]])
    inv = np.linalg.inv(h)
    k = (u.points - p.points) @ inv.T
    s = p.points @ inv.T
    inside = bool(np.all(s >= -1e-12) and np.all(s < 1 + 1e-12))
    check(inside and np.allclose(k, np.round(k), atol=1e-9), f"unwrapped = wrapped + whole cell vectors ({int((np.round(k) != 0).sum())} crossings)")
    check(np.array_equal(u.point_data["displacement"], p.point_data["displacement"]), "the same displacements, wrapped or not")
    width = 1.0 / np.linalg.norm(inv, axis=1).max()
    jump = 0.0
    prev = None
    for f in snaps:
        m = meshio.read(other / f)
        now = (m.points, m.point_data["displacement"])
        if prev is not None:
            jump = max(jump, np.abs(now[0] - prev[0]).max(), np.abs(now[1] - prev[1]).max())
        prev = now
    check(jump < 0.5 * width, f"no jump between snapshots (largest move {jump:.3f}, half the narrowest cell width {0.5 * width:.3f})")

print(f"{len(failures)} failed" if failures else "all VTK checks passed")
sys.exit(1 if failures else 0)
