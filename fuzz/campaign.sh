#!/usr/bin/env bash
# A longer fuzzing campaign than CI's, by hand: every target (or those named) for SECONDS each
# with a fresh seed, growing fuzz/corpus/T; a crash stops the campaign and names the input to
# keep in fuzz/regressions/T once fixed (CI replays those first, on every run).
#
#   bash fuzz/campaign.sh [SECONDS] [TARGET...]     # default: 1800 s, every target
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-1800}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(step scene packing_csv packing_yade)
command -v cargo-fuzz >/dev/null 2>&1 || cargo install cargo-fuzz --locked
cargo +nightly fuzz build
for t in "${targets[@]}"; do
  seed=$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')
  mkdir -p "corpus/$t"
  echo "fuzz/$t: $seconds s, seed $seed"
  if ! cargo +nightly fuzz run "$t" "corpus/$t" "regressions/$t" -- -seed="$seed" -max_total_time="$seconds" \
    >"target/campaign-$t.log" 2>&1; then
    tail -40 "target/campaign-$t.log"
    echo "fuzz/$t found a failure (seed $seed): its input is in fuzz/artifacts/$t" >&2
    exit 1
  fi
  grep -E '^Done' "target/campaign-$t.log" | tail -1
done
