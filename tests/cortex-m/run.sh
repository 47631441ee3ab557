#!/usr/bin/env bash
# Runs the shared scene on an emulated Cortex-M4F (qemu-system-arm, mps2-an386) and on the host,
# prints `checksum host=H qemu=Q` and exits 0 only when they are equal, bit for bit (the host
# runs it on the baseline instruction set, on every other one it dispatches to at run time, and
# built for x86-64-v3).
# Installs what it needs: the thumbv7em-none-eabihf target and the qemu-system-arm package.
set -euo pipefail
cd "$(dirname "$0")"
export CARGO_TERM_COLOR=never
rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || rustup target add thumbv7em-none-eabihf
if ! command -v qemu-system-arm >/dev/null 2>&1; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm) >/dev/null
fi
cargo build --release -q -p dimdem-cm-firmware --target thumbv7em-none-eabihf
elf=target/thumbv7em-none-eabihf/release/dimdem-cm-firmware
out=$(timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
  -semihosting-config enable=on,target=native -kernel "$elf" 2>&1) || { echo "$out"; echo "qemu run failed" >&2; exit 1; }
echo "$out"
q=$(sed -n 's/.*dimdem-cortex-m checksum=\([0-9a-f]*\).*/\1/p' <<<"$out")
cargo build --release -q -p dimdem-cm-host
hout=$(./target/release/dimdem-cm-host)
echo "$hout"
h=$(sed -n 's/.*dimdem-host checksum=\([0-9a-f]*\).*/\1/p' <<<"$hout")
# the step dispatched at run time to every other instruction set the machine has (AVX2,
# AVX-512): each must give the baseline's checksum ($d is the first that differs, else $h)
d=$h
for c in $(sed -n 's/.*dimdem-host-[a-z0-9]* checksum=\([0-9a-f]*\).*/\1/p' <<<"$hout"); do
  [ "$c" = "$h" ] || { d=$c; break; }
done
if command -v llvm-size >/dev/null 2>&1; then
  llvm-size -A "$elf" | awk '$1 == ".data" || $1 == ".bss" || $1 == ".uninit" || $1 == ".text" { print "firmware section " $1 ": " $2 " B" }'
  echo "firmware static RAM (.data + .bss): $(llvm-size -A "$elf" | awk '$1 == ".data" || $1 == ".bss" { s += $2 } END { print s }') B; the world itself lives on the stack (see the footprint line)"
fi
# The same host scene built for AVX2 (x86-64-v3): the kernel's results must not depend on the
# instruction set the compiler was allowed (wider vectors, no FMA contraction in Rust).
a=$h
if grep -qw avx2 /proc/cpuinfo 2>/dev/null; then
  RUSTFLAGS="-C target-cpu=x86-64-v3" cargo build --release -q -p dimdem-cm-host --target-dir target/x86-64-v3
  aout=$(./target/x86-64-v3/release/dimdem-cm-host)
  a=$(sed -n 's/.*dimdem-host checksum=\([0-9a-f]*\).*/\1/p' <<<"$aout")
  echo "checksum host-avx2=${a:-missing}"
else
  echo "SKIPPED: this machine has no AVX2, the build for x86-64-v3 was not compared"
fi
# the scene shears the cell through one flip on both sides
fq=$(sed -n 's/.*dimdem-cortex-m .*flips=\([0-9]*\).*/\1/p' <<<"$out")
fh=$(sed -n 's/.*dimdem-host checksum=.*flips=\([0-9]*\).*/\1/p' <<<"$hout")
echo "flips host=${fh:-missing} qemu=${fq:-missing}"
[ "${fq:-0}" -ge 1 ] && [ "$fq" = "$fh" ] || { echo "the scene did not flip the cell on both sides" >&2; exit 1; }
echo "checksum host=${h:-missing} qemu=${q:-missing}"
[ -n "$h" ] && [ "$h" = "$q" ] && [ "$h" = "$a" ] && [ "$h" = "$d" ]
