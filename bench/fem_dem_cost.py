"""What a Gauss point's cell costs in FEM×DEM, against Yade on the same packing.

    python bench/fem_dem_cost.py [STEPS] [--yade yade]

Prepares the default scene's 1,000-sphere sample (its isotropic stage), then times, in one
process:

- ``deform``: the cell stepped STEPS times in one call (the DEM work alone);
- ``increment``: what a worker does per Newton iteration (``dimdem.multiscale.respond``):
  restore from the snapshot, deform by an increment of STEPS steps, read the stress and the
  tangent, snapshot; and the pickling of the increment and of the response (what a process
  pool ships);
- Yade (``yade -j 1``, bench/yade_cell.py), when found: the same packing, periodic, Hertz–Mindlin
  with friction, a constant velocity gradient of the same strain per step, STEPS steps.

The increment compresses the cell axially by ``--strain`` (default 1e-3, an FE increment's
size) over STEPS steps, so that both cells keep about the contacts they start with.

Prints cell-steps per second per core for each, the ratio to Yade, and what the 8,192 cells of
Guo & Zhao's 3D problem would take per Newton iteration of STEPS steps on 16 cores at that
rate. The machine is shared: compare figures of one run.
"""

from __future__ import annotations

import argparse
import pathlib
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
import warnings

import dimdem
from dimdem.multiscale import Increment, respond

REPO = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("steps", nargs="?", type=int, default=2000)
    ap.add_argument("--strain", type=float, default=1e-3, help="the increment's axial strain")
    ap.add_argument("--yade", default=shutil.which("yade") or shutil.which("yade-batch"))
    a = ap.parse_args()
    scene = dimdem.Scene.default()
    iso = scene.to_dict()["stage"][0]
    tmp = pathlib.Path(tempfile.mkdtemp())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = dimdem.run(scene.replace({"stage": [iso]}), out=tmp / "prep", save_packing=True, keep_state=True)
    n = len(res.final_packing["radius"])
    cell = dimdem.Cell.from_result(res)
    # the increment's strain over STEPS steps (at the cell's present step), the same strain
    # per step in Yade
    rate = a.strain / (a.steps * cell.dt)
    grad = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -a.strain))
    L = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -rate]]
    t = time.perf_counter()
    cell.deform(L, steps=a.steps)
    deform = time.perf_counter() - t
    inc = Increment(res.snapshot, grad, rate)
    t = time.perf_counter()
    out = respond(inc)
    increment = time.perf_counter() - t
    t = time.perf_counter()
    for _ in range(5):
        pickle.loads(pickle.dumps(inc))
        pickle.loads(pickle.dumps(out))
    shipping = (time.perf_counter() - t) / 5
    print(f"{n} spheres, {a.steps} steps per increment, snapshot {len(res.snapshot) / 1e6:.2f} MB")
    contacts = cell.measures()["z"] * n / 2
    print(f"dimdem deform:    {a.steps / deform:9.0f} cell-steps/s ({deform:.3f} s, {contacts:.0f} contacts at the end)")
    print(f"dimdem increment: {out.steps / increment:9.0f} cell-steps/s ({increment:.3f} s: restore, "
          f"{out.steps} steps, stress, tangent, snapshot); pickling both ways {shipping * 1e3:.1f} ms "
          f"({100 * shipping / increment:.1f} % of it)")
    rates = {"dimdem": out.steps / (increment + shipping)}
    if a.yade:
        txt = tmp / "prep" / "packing-stage1.txt"
        done = subprocess.run([a.yade, "-j", "1", "-n", "-x", str(REPO / "bench" / "yade_cell.py"), str(txt),
                               str(a.steps), "0.3", repr(a.strain / a.steps)], capture_output=True, text=True,
                              timeout=3600)
        line = [x for x in done.stdout.splitlines() if x.startswith("yade ")]
        if done.returncode != 0 or not line:
            print(done.stdout[-2000:], done.stderr[-2000:], file=sys.stderr)
            sys.exit("yade failed")
        wall = float(line[-1].split()[5])
        rates["yade"] = a.steps / wall
        print(f"Yade (1 thread):  {rates['yade']:9.0f} cell-steps/s ({line[-1]})")
        print(f"dimdem / Yade, per Newton iteration of a cell with shipping: {rates['dimdem'] / rates['yade']:.1f}x")
    for name, r in rates.items():
        print(f"Guo & Zhao's 8,192 cells, one iteration of {a.steps} steps on 16 cores, {name}: "
              f"{8192 * a.steps / (16 * r):.0f} s")


if __name__ == "__main__":
    main()
