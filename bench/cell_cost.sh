#!/usr/bin/env bash
# What the general (triclinic) cell costs per step against the box: the same 500-sphere
# packing stepped 20,000 times as a box under axial loading, as a general cell under a
# stretching with off-diagonal D, and as a spinning cell. Prints the wall time of each;
# compare them within one run (the machine is shared).
set -euo pipefail
cd "$(dirname "$0")/cell_cost"
cargo build --release -q -p dimdem
bin=../../target/release/dimdem
$bin run prepare.toml --out out/prepare --quiet --save-packing >/dev/null 2>&1
for k in box shear spin; do
  printf '%-6s ' "$k"; $bin run "$k.toml" --out "out/$k" --quiet 2>/dev/null
done
