"""What chunking a step-by-step cell costs: the same total of steps in one call and in calls of
few steps each (as a coupling that exchanges data every few steps makes them), alternated, the
minimum of several repeats each. The bits are the same either way (the tests check it); only
the time differs.

    python bench/cell_chunks.py [TOTAL] [REPEATS]
"""

import sys
import time
import warnings

import dimdem


def main() -> None:
    total = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    warnings.simplefilter("ignore", RuntimeWarning)
    scene = dimdem.Scene.default()
    d = scene.to_dict()
    start = dimdem.run(scene.replace({"stage": [d["stage"][0]]}))   # the consolidated sample
    rate = d["stage"][1]["strain_rate"]
    sigma = d["stage"][0]["stress"]
    L = [[0, 0, 0], [0, 0, 0], [0, 0, -rate]]
    held = {"xx": sigma, "yy": sigma}
    print(f"{len(dimdem.Cell.from_result(start))} spheres, {total} steps per measurement")
    for chunk in (total, 100, 10, 1):
        best = float("inf")
        for _ in range(repeats):
            cell = dimdem.Cell.from_result(start)
            t = time.perf_counter()
            for _ in range(total // chunk):
                cell.deform(L, steps=chunk, stress=held)
            best = min(best, time.perf_counter() - t)
        print(f"calls of {chunk:5d} steps: {1e6 * best / total:8.2f} µs per step")


if __name__ == "__main__":
    main()
