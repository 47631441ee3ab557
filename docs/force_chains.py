"""Draws the force chains of a dimdem run's last VTK snapshot, as in the README:

    cargo run --release -- run --out out --vtk-every 10000
    python3 docs/force_chains.py out docs/force_chains.png

Every contact is a line from a sphere to the nearest image of its partner, projected on the
x-z plane (z is the axial direction of the triaxial test), its width and darkness growing with
the normal force; the thin outline is the periodic cell. Needs meshio and matplotlib (PyPI).
"""
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import meshio
import numpy as np
from matplotlib.collections import LineCollection

out, png = Path(sys.argv[1]), sys.argv[2]
files = re.findall(r'file="([^"]+)"', (out / "contacts.pvd").read_text())
c = meshio.read(out / files[-1])
cell = meshio.read(out / re.findall(r'file="([^"]+)"', (out / "cell.pvd").read_text())[-1])
t = float(np.ravel(c.field_data["TimeValue"])[0]) if "TimeValue" in c.field_data else float("nan")
lines = c.cells_dict["line"]
fn = np.ravel(c.cell_data["normal_force"][0])
seg = c.points[lines][:, :, [0, 2]]
w = fn / fn.mean()
order = np.argsort(w)
fig, ax = plt.subplots(figsize=(6.4, 6.4), dpi=120)
ax.add_collection(LineCollection(seg[order], linewidths=0.4 + 1.6 * np.clip(w[order], 0, 4), colors=plt.cm.inferno_r(np.clip(w[order] / 4, 0.1, 1))))
h = cell.points.max(axis=0)
ax.plot([0, h[0], h[0], 0, 0], [0, 0, h[2], h[2], 0], color="0.6", lw=0.8)
ax.set_aspect("equal")
ax.set_xlim(-1, h[0] + 1)
ax.set_ylim(-1, h[2] + 1)
ax.set_xlabel("x (L0)")
ax.set_ylabel("z, axial (L0)")
ax.set_title(f"force chains: {len(fn)} contacts, line width ~ F_n / mean (t = {t:.0f} T0)")
fig.tight_layout()
fig.savefig(png)
print(f"{png}: {len(fn)} contacts, F_n max/mean = {fn.max() / fn.mean():.2f}")
