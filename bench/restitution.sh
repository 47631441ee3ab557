#!/usr/bin/env bash
# The coefficient of restitution of the contact dashpots (#29): LIGGGHTS's `model hertz` and
# dimdem's (core/src/dashpot.rs), the same law, on a head-on impact of two 1 mm spheres
# (E = 1e7 Pa, ν = 0.3, ρ = 2500 kg/m³, no friction) at e = 0.1, 0.5, 0.9.
#   LIGGGHTS: 0.1 and 1 m/s, 1e-8 s steps (about 10,000 per contact).
#   dimdem:   tests/tests/analytic.rs `dashpot_restitution_of_a_head_on_impact`, three speeds
#             over two decades (e does not depend on the speed: c ∝ δ^{1/4}), 100 to 800 steps
#             per contact (its error is first order in Δt̃).
# Usage: bench/restitution.sh   (installs Debian's liggghts when missing; about a minute)
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v liggghts >/dev/null 2>&1; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liggghts) >/dev/null
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "LIGGGHTS $(dpkg-query -W -f='${Version}' liggghts 2>/dev/null || echo '?')"
for e in 0.1 0.5 0.9; do
  for v in 0.1 1.0; do
    liggghts -echo none -screen none -log "$work/log" -var e "$e" -var v "$v" -var n 100000 \
      -in bench/restitution_liggghts.in
    got=$(sed -n 's/^RESULT .*e_measured=\([-0-9.e]*\).*/\1/p' "$work/log")
    printf 'liggghts e=%s v=%s m/s: measured %.4f\n' "$e" "$v" "$got"
    awk -v g="$got" -v e="$e" 'BEGIN { exit !(g > 0.99 * e && g < 1.01 * e) }' ||
      { echo "LIGGGHTS does not return e=$e within 1 %" >&2; exit 1; }
  done
done
cargo test --release -q -p dimdem-tests --test analytic dashpot_restitution -- --nocapture 2>&1 |
  grep -E 't_c/dt=800|test result' | sed 's/^/dimdem /'
