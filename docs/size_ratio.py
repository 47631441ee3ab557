"""Charts what a size ratio costs, as in the README, from one run of the benchmark:

    dimdem bench --size-ratio 1.25,1.5,4,10,20 > docs/bench_size_ratio.txt
    python3 docs/size_ratio.py docs/bench_size_ratio.txt docs/size_ratio.svg

Left: steps to the same strain at the same rate, relative to spheres all of R_max (Δt_c follows
R_min: λ times the steps), and the spheres the benchmark needed for a periodic cell of its
coarse spheres at 30 % fines by volume (measured: the cell must stay 2·(2·R_max + skin) wide).
Right: ns per particle-step and per contact-step of each stage (measured, one run). Needs
matplotlib (PyPI).
"""
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

LINE = re.compile(
    r"size_ratio=(?P<r>[\d.]+) fines=\S+ (?:order=\S+ )?stage(?P<s>\d) ns_per_particle_step=(?P<np>[\d.]+) "
    r"ns_per_contact_step=(?P<nc>[\d.]+).*\((?P<steps>\d+) steps, (?:\d+ rebuilds, )?(?P<n>\d+) particles\)"
)


def main(src, dst):
    rows = {}
    for line in open(src):
        m = LINE.search(line)
        if m:
            r = float(m["r"])
            rows.setdefault(r, {})[int(m["s"])] = (float(m["np"]), float(m["nc"]), int(m["n"]))
    ratios = sorted(rows)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(ratios, ratios, "o-", label="steps to the same strain (× spheres of R_max)")
    a.plot(ratios, [rows[r][1][2] / rows[ratios[0]][1][2] for r in ratios], "s--",
           label=f"spheres for a periodic cell (× {rows[ratios[0]][1][2]})")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("size ratio R_max/R_min")
    a.set_title("what a ratio costs before the search")
    a.legend(fontsize=8)
    for s, style in [(1, "-"), (2, "--")]:
        b.plot(ratios, [rows[r][s][0] for r in ratios], "o" + style, label=f"stage {s}: ns per particle-step")
        b.plot(ratios, [rows[r][s][1] for r in ratios], "s" + style, label=f"stage {s}: ns per contact-step")
    b.set_xscale("log")
    b.set_ylim(bottom=0)
    b.set_xlabel("size ratio R_max/R_min")
    b.set_title("cost per step (dimdem bench --size-ratio)")
    b.legend(fontsize=8)
    for ax in (a, b):
        ax.set_xticks(ratios)
        ax.set_xticklabels([f"{r:g}" for r in ratios])
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(dst)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
