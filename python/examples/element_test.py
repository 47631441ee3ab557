"""An element test from Python: a scene's run, and its shear stage's q/p and volumetric strain
against the axial strain, drawn with matplotlib.

    python python/examples/element_test.py [SCENE.toml] [--out element_test.png]

Without a scene it runs the built-in default (1,000 spheres, isotropic compression then drained
triaxial compression to eps_a = 0.10: about 3 s).
"""

from __future__ import annotations

import argparse
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import dimdem  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", help="scene file (default: the built-in default scene)")
    ap.add_argument("--out", default="element_test.png", help="the picture (PNG)")
    a = ap.parse_args(argv)
    scene = dimdem.Scene.load(a.scene) if a.scene else dimdem.Scene.default()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # margin warnings: in res.warnings
        res = dimdem.run(scene)
    h = res.history
    last = h["stage"] == h["stage"][-1]          # the last stage: the shear of an element test
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6, 6))
    top.plot(h["eps_a"][last], h["q_over_p"][last])
    top.set_ylabel("q/p")
    top.set_title(f"{scene.source}: {h['kind'][last][0]}")
    bottom.plot(h["eps_a"][last], h["eps_v"][last])
    bottom.set_xlabel("axial strain eps_a")
    bottom.set_ylabel("volumetric strain eps_v")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"status {res.status}, {res.steps} steps, peak q/p = {res.summary['peak_q_over_p']:.4f} "
          f"at eps_a = {res.summary['eps_a_at_peak']:.4f}; picture in {a.out}")


if __name__ == "__main__":
    main()
