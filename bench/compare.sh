#!/usr/bin/env bash
# Runs dimdem's benchmark and the LAMMPS peer on the speed reference scene back to back
# (../shared/bench/REFERENCE.md) and prints the cost ratio of each stage. A benchmark, not a
# test: the machine is shared and noisy, so only ratios measured in the same run count.
# dimdem runs twice: the portable build (the x86_64 baseline, SSE2: what `cargo build` makes)
# and a build for this machine's CPU (`-C target-cpu=native`: AVX2 or wider; the results are
# bit-identical, see tests/cortex-m/run.sh). LAMMPS is Debian's generic build.
# Usage: bench/compare.sh [--n N]   (LAMMPS always runs the reference 4096 spheres)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
shared=${DIMDEM_SHARED:-$here/../shared}
cd "$here"
cargo build --release -q -p dimdem
RUSTFLAGS="-C target-cpu=native" cargo build --release -q -p dimdem --target-dir target/native
work=$(mktemp -d)
./target/release/dimdem bench "$@" | tee "$work/dimdem.txt"
./target/native/release/dimdem bench "$@" | sed 's/^dimdem /dimdem-native /' | tee "$work/native.txt"
bash "$shared/bench/lammps-reference.sh" "$work/lammps" 2>/dev/null | tee "$work/lammps.txt" || {
  mkdir -p "$work/lammps"; bash "$shared/bench/lammps-reference.sh" "$work/lammps" | tee "$work/lammps.txt"; }
val() { sed -n "s/^$2 $3 ns_per_particle_step=\([0-9.]*\).*/\1/p" "$work/$1.txt"; }
for s in stage1 stage2; do
  l=$(val lammps lammps $s)
  for b in dimdem:dimdem native:dimdem-native; do
    d=$(val "${b%%:*}" "${b##*:}" $s)
    awk -v d="$d" -v l="$l" -v s="$s" -v b="${b##*:}" \
      'BEGIN { printf "ratio %s %s/lammps = %.3f (%.1f ns vs %.1f ns per particle-step)\n", s, b, d / l, d, l }'
  done
done
