"""The overhead of Python: `dimdem.run` of the default scene against `dimdem run` (the binary
given), both writing their files, the minimum of several runs each, alternated (the machine is
shared and noisy: compare the two in the same run, never against a figure).

    python bench/python_overhead.py target/release/dimdem [REPEATS]
"""

import subprocess
import sys
import tempfile
import time
import warnings

import dimdem


def main() -> None:
    cli = sys.argv[1]
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    warnings.simplefilter("ignore", RuntimeWarning)  # the default scene's margin warnings
    scene = dimdem.Scene.default()
    with tempfile.TemporaryDirectory() as tmp:
        t_cli, t_py = [], []
        for k in range(repeats):
            t = time.perf_counter()
            subprocess.run([cli, "run", "--out", f"{tmp}/cli{k}", "--quiet"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            t_cli.append(time.perf_counter() - t)
            t = time.perf_counter()
            dimdem.run(scene, out=f"{tmp}/py{k}")
            t_py.append(time.perf_counter() - t)
    print(f"dimdem run: min {min(t_cli):.3f} s; dimdem.run: min {min(t_py):.3f} s; "
          f"Python / command line = {min(t_py) / min(t_cli):.4f}")


if __name__ == "__main__":
    main()
