#!/usr/bin/env bash
# Runs dimdem's benchmark and the LAMMPS peer on the speed reference scene back to back
# (../shared/bench/REFERENCE.md) and prints the cost ratio of each stage. A benchmark, not a
# test: the machine is shared and noisy, so only ratios measured in the same run count.
# Usage: bench/compare.sh [--n N]   (LAMMPS always runs the reference 4096 spheres)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
shared=${DIMDEM_SHARED:-$here/../shared}
cd "$here"
cargo build --release -q -p dimdem
work=$(mktemp -d)
./target/release/dimdem bench "$@" | tee "$work/dimdem.txt"
bash "$shared/bench/lammps-reference.sh" "$work/lammps" 2>/dev/null | tee "$work/lammps.txt" || {
  mkdir -p "$work/lammps"; bash "$shared/bench/lammps-reference.sh" "$work/lammps" | tee "$work/lammps.txt"; }
val() { sed -n "s/^$1 $2 ns_per_particle_step=\([0-9.]*\).*/\1/p" "$work/$1.txt"; }
for s in stage1 stage2; do
  d=$(val dimdem $s); l=$(val lammps $s)
  awk -v d="$d" -v l="$l" -v s="$s" 'BEGIN { printf "ratio %s dimdem/lammps = %.3f (%.1f ns vs %.1f ns per particle-step)\n", s, d / l, d, l }'
done
