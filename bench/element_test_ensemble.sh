#!/usr/bin/env bash
# The reference of the element test's peak q/p (tests/tests/cell_loading.rs,
# isotropic_then_triaxial_1000_spheres): the same protocol, scenes/paper_style.toml, on the
# packings of seeds 1–16; prints each peak and their mean and standard deviation.
# Usage: bench/element_test_ensemble.sh [DIR]   (about 2.5 minutes on one core)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-$(mktemp -d)}
mkdir -p "$dir"
cargo build --release -q
for s in $(seq 1 16); do
  sed "s/^seed = 42$/seed = $s/" scenes/paper_style.toml >"$dir/seed$s.toml"
  grep -q "^seed = $s$" "$dir/seed$s.toml"
  ./target/release/dimdem run "$dir/seed$s.toml" --out "$dir/seed$s" --quiet >/dev/null
done
python3 - "$dir" <<'PY'
import json, statistics, sys
peaks = [json.load(open(f"{sys.argv[1]}/seed{s}/summary.json"))["peak_q_over_p"] for s in range(1, 17)]
for s, p in enumerate(peaks, 1):
    print(f"seed {s:2}: peak q/p {p:.4f}")
print(f"peak q/p over 16 packings: mean {statistics.mean(peaks):.4f}, standard deviation {statistics.stdev(peaks):.4f}")
PY
