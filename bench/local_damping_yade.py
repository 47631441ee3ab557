"""Cundall's local damping against Yade: the same drained triaxial tests in both codes (#29).

    python bench/local_damping_yade.py [--replicas K] [--until EPS] [--out DIR] [--yade yade]

The glass beads of scenes/glass_beads_si.toml (1,000 spheres, E = 70 GPa, rho = 2,500 kg/m3,
nu = 0.3, mu = 0.5) are compressed isotropically to 7 MPa by dimdem; the packing is written in
Yade's text format and copied K times, copy k with every sphere moved by 1e-6 R in a random
direction (k = 0 unmoved), so that each code's own runs of the chaotic shear spread as they
will. Every copy is then sheared in both codes at the scene's rate (105.8 /s, I ~ 2e-3) to
the axial strain EPS with the lateral stress held at 7 MPa, with local damping alone:

- dimdem: `local_damping = alpha`, `damping_ratio = 0`, its lateral servo;
- Yade 2023.02a (`yade -j 1`, bench/yade_triaxial.py): `NewtonIntegrator(damping=alpha)`,
  Hertz-Mindlin (`Ip2_FrictMat_FrictMat_MindlinPhys`), `PeriTriaxController` with the cell's
  own dynamics (`dynCell`);

both at the fixed step 0.5 dt_c (= Yade's `PWaveTimeStep()`), for alpha = 0.05 and 0.2. With
`--path isochoric` both codes impose the velocity gradient diag(r/2, r/2, -r) instead, no
servo in either: the kinematics are then the same, and only the contact law, the damping and
the integration differ (the sample, loose after its frictional compression, liquefies).

Both start from positions only (no velocities, no tangential
history). At each axial strain of a grid it prints both ensembles' mean q/p and eps_v, their
standard deviations, the difference of the means with its standard error, and whether dimdem's
mean lies within Yade's spread (Yade's mean +- 2 of its standard deviations); `DIR/yade_*.csv`
and `DIR/dimdem_*.csv` keep every curve and `DIR/comparison_PATH.csv` the table.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import math
import pathlib
import random
import shutil
import subprocess
import sys
import warnings

import numpy as np

import dimdem

REPO = pathlib.Path(__file__).resolve().parents[1]
ALPHAS = (0.05, 0.2)
#: both codes' fixed step, of dimdem's dt_c = 2 R_min sqrt(rho/E) (Yade's PWaveTimeStep() is
#: R_min sqrt(rho/E), so this is exactly it)
DT_OVER_DT_C = 0.5
GRID = (0.001, 0.0025, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1)


def perturbed(text: str, seed: int, size: float) -> str:
    """The packing with every sphere moved by `size` of its radius in a random direction."""
    if seed == 0:
        return text
    rng = random.Random(seed)
    out = []
    for line in text.splitlines():
        if not line.strip() or line.startswith("#"):
            out.append(line)
            continue
        x, y, z, r = (float(v) for v in line.split()[:4])
        u = [rng.gauss(0.0, 1.0) for _ in range(3)]
        n = math.sqrt(sum(c * c for c in u))
        x, y, z = (c + size * r * d / n for c, d in zip((x, y, z), u))
        out.append(f"{x!r} {y!r} {z!r} {r!r}")
    return "\n".join(out) + "\n"


def dimdem_run(base: dict, packing: pathlib.Path, alpha: float, until: float, path: str):
    d = dict(base)
    d.pop("particles")
    d["particles"] = {"packing": str(packing)}
    numerics = {k: v for k, v in base["numerics"].items() if k not in ("time_step", "safety")}
    d["numerics"] = dict(numerics, damping_ratio=0.0, local_damping=alpha, output_every=20,
                         dt_over_dt_c=DT_OVER_DT_C, stability="rigorous")
    shear = dict(base["stage"][1], until_axial_strain=until)
    shear.pop("damping_ratio", None)
    if path == "isochoric":
        r = shear["strain_rate"]
        shear = {"kind": "deformation", "velocity_gradient": [[r / 2, 0, 0], [0, r / 2, 0], [0, 0, -r]],
                 "duration": until / r}
    d["stage"] = [shear]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = dimdem.run(dimdem.Scene.from_dict(d))
    h = res.history
    return h["eps_a"], h["eps_v"], h["q_over_p"], h["p"]


def at(x, y, grid):
    """y at each strain of the grid, NaN outside the curve (its end within round-off)."""
    return np.interp(grid, x, y, left=np.nan, right=y[-1] if x[-1] >= grid[-1] * (1 - 1e-6) else np.nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--until", type=float, default=0.1)
    ap.add_argument("--out", default="local_damping_yade")
    ap.add_argument("--yade", default=shutil.which("yade"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--path", choices=("triaxial", "isochoric"), default="triaxial")
    a = ap.parse_args()
    if not a.yade:
        sys.exit("yade not found (apt-get install yade)")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    base = dimdem.Scene.load(REPO / "scenes" / "glass_beads_si.toml").to_dict()
    iso = dict(base["stage"][0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        dimdem.run(dimdem.Scene.from_dict(dict(base, stage=[iso])), out=out / "prep", save_packing=True)
    text = (out / "prep" / "packing-stage1.txt").read_text()
    copies = []
    for k in range(a.replicas):
        path = out / f"packing_{k}.txt"
        path.write_text(perturbed(text, k, 1e-6))
        copies.append(path)
    mat, shear = base["material"], base["stage"][1]
    grid = np.array([g for g in GRID if g <= a.until])
    rows = ["path,alpha,eps_a,measure,dimdem_mean,dimdem_sd,yade_mean,yade_sd,difference,se,within_yade_spread"]
    for alpha in ALPHAS:
        curves = {"dimdem": [], "yade": []}
        for k, path in enumerate(copies):
            e, v, qp, pe = dimdem_run(base, path, alpha, a.until, a.path)
            curves["dimdem"].append((e, v, qp, pe))
            np.savetxt(out / f"dimdem_{a.path}_{alpha}_{k}.csv", np.column_stack([e, v, qp, pe]), delimiter=",",
                       header="eps_a,eps_v,q_over_p,p_over_E", comments="")
        t0 = dimdem.units(density=mat["density"], youngs=mat["youngs_modulus"],
                          r_min=base["particles"]["radius_min"])["t0_s"]
        dt = DT_OVER_DT_C * t0                 # dt_c = T0 at L0 = 2 R_min
        servo = max(10 * shear["strain_rate"], 1e-3 / t0)

        def yade(k: int) -> pathlib.Path:
            csv = out / f"yade_{a.path}_{alpha}_{k}.csv"
            args = [a.yade, "-j", "1", "-n", "-x", str(REPO / "bench" / "yade_triaxial.py"), str(copies[k]),
                    str(csv), str(alpha), repr(dt), repr(shear["strain_rate"]), repr(a.until),
                    repr(shear["lateral_stress"]), repr(mat["youngs_modulus"]), repr(mat["poisson"]),
                    repr(mat["density"]), repr(mat["friction"]), repr(servo), a.path]
            done = subprocess.run(args, capture_output=True, text=True, timeout=7200)
            if done.returncode != 0:
                raise RuntimeError(done.stdout[-1500:] + done.stderr[-1500:])
            print("  " + [x for x in done.stdout.splitlines() if x.startswith("yade ")][-1], flush=True)
            return csv

        print(f"{a.path}, alpha = {alpha}: both at dt = {dt:.4g} s, servo cap {servo:.4g} /s", flush=True)
        with cf.ThreadPoolExecutor(a.jobs) as pool:
            for csv in pool.map(yade, range(a.replicas)):
                y = np.loadtxt(csv, delimiter=",", skiprows=1)
                curves["yade"].append((y[:, 0], y[:, 1], y[:, 4], y[:, 2] / mat["youngs_modulus"]))
        print(f"{'eps_a':>7} {'measure':>8} {'dimdem':>16} {'Yade':>16} {'difference':>17} within")
        measures = ((2, "q/p"), (1, "eps_v"), (3, "p/E")) if a.path == "triaxial" else ((2, "q/p"), (3, "p/E"))
        for m, name in measures:
            vals = {c: np.array([at(r[0], r[m], grid) for r in curves[c]]) for c in curves}
            for g, col in zip(grid, range(len(grid))):
                d, y = vals["dimdem"][:, col], vals["yade"][:, col]
                dm, ds, ym, ys = d.mean(), d.std(ddof=1), y.mean(), y.std(ddof=1)
                se = math.sqrt(ds * ds / len(d) + ys * ys / len(y))
                within = abs(dm - ym) <= 2 * ys
                print(f"{g:7.4f} {name:>8} {dm:8.3g}±{ds:.2g} {ym:8.3g}±{ys:.2g} {dm - ym:+8.2g}±{se:.2g} "
                      f"{'yes' if within else 'NO'}")
                rows.append(f"{a.path},{alpha},{g},{name},{dm!r},{ds!r},{ym!r},{ys!r},{dm - ym!r},{se!r},{within}")
    (out / f"comparison_{a.path}.csv").write_text("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
