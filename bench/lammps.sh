#!/usr/bin/env bash
# The LAMMPS side of the speed reference scene (bench/REFERENCE.md): runs bench/lammps.in on one
# thread and prints, per stage, `lammps stageK ns_per_particle_step=...`, then the final mean
# stress. Installs Debian's `lammps` when `lmp` is missing.
# Usage: bench/lammps.sh [WORKDIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=${1:-$(mktemp -d)}
mkdir -p "$work"
command -v lmp >/dev/null 2>&1 ||
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq lammps) >/dev/null
cd "$work"
OMP_NUM_THREADS=1 lmp -in "$here/lammps.in" -log lammps.log >lammps.out 2>&1
# "Loop time of T on P procs for S steps with A atoms": one line per run
awk '/^Loop time of/ { k++; printf "lammps stage%d ns_per_particle_step=%.1f (loop %.2f s, %d steps, %d particles)\n", k, $4 * 1e9 / ($9 * $12), $4, $9, $12 }' lammps.out
awk '$1 == 70000 { printf "lammps final p/E=%s\n", $4 }' lammps.out
