#!/usr/bin/env bash
# Runs dimdem's benchmark and the LAMMPS peer on the speed reference scene back to back
# (bench/REFERENCE.md) and prints the cost ratio of each stage. A benchmark, not a
# test: the machine is shared and noisy, so only ratios measured in the same run count.
# dimdem is the portable build (`cargo build --release`) and runs twice: with the step it
# picks at run time (`--isa auto`: AVX-512 or AVX2 where the processor has them) and with the x86_64
# baseline forced (`--isa baseline`: SSE2). The two must end in the same state (the checksum
# lines are compared). LAMMPS is Debian's generic build.
# Usage: bench/compare.sh [--n N]   (LAMMPS always runs the reference 4096 spheres)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
cargo build --release -q -p dimdem
work=$(mktemp -d)
./target/release/dimdem bench "$@" | tee "$work/dimdem.txt"
./target/release/dimdem bench --isa baseline "$@" | sed 's/^dimdem /dimdem-baseline /' | tee "$work/baseline.txt"
bash bench/lammps.sh "$work/lammps" | tee "$work/lammps.txt"
val() { sed -n "s/^$2 $3 ns_per_particle_step=\([0-9.]*\).*/\1/p" "$work/$1.txt"; }
sum() { sed -n 's/.*checksum=\([0-9a-f]*\).*/\1/p' "$work/$1.txt"; }
if [ "$(sum dimdem)" != "$(sum baseline)" ]; then
  echo "error: the two instruction sets ended in different states ($(sum dimdem) vs $(sum baseline))" >&2
  exit 1
fi
# the full benchmark (no options) ends at the checksum the README quotes; the README test
# checks the shortened one (`--shorten 10`), this script the full one
if [ $# -eq 0 ]; then
  quoted=$(sed -n 's/.*checksums: `\([0-9a-f]*\)` for both.*/\1/p' README.md)
  if [ "$(sum dimdem)" != "$quoted" ]; then
    echo "error: the benchmark ended at $(sum dimdem), the README quotes $quoted" >&2
    exit 1
  fi
fi
for s in stage1 stage2; do
  l=$(val lammps lammps $s)
  for b in dimdem:dimdem baseline:dimdem-baseline; do
    d=$(val "${b%%:*}" "${b##*:}" $s)
    awk -v d="$d" -v l="$l" -v s="$s" -v b="${b##*:}" \
      'BEGIN { printf "ratio %s %s/lammps = %.3f (%.1f ns vs %.1f ns per particle-step)\n", s, b, d / l, d, l }'
  done
done
