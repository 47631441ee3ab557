#!/usr/bin/env bash
# The reference of the steady stress ratio of drained simple shear
# (tests/tests/cell_loading.rs, drained_simple_shear_reaches_a_steady_stress_ratio): the same
# protocol — scenes/paper_style.toml's isotropic stage, then v_x = γ̇·y at γ̇ = 1e-4 with σ_yy
# held at 1e-4 to γ = 2.4 — on the packings of seeds 1–16; prints each packing's mean τ/σ_n
# over γ ≥ 0.8 and their mean and standard deviation.
# Usage: bench/simple_shear_ensemble.sh [DIR]   (about 4 minutes on two cores)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-$(mktemp -d)}
mkdir -p "$dir"
cargo build --release -q
head=$(sed -n '1,/^kind = "triaxial"/p' scenes/paper_style.toml | sed '$d' | sed '$d')
for s in $(seq 1 16); do
  {
    sed "s/^seed = 42$/seed = $s/" <<<"$head"
    printf '\n[[stage]]\nkind = "simple_shear"\nshear_rate = 1e-4\nnormal_stress = 1e-4\nservo_max_rate = 1e-3\nuntil_shear_strain = 2.4\n'
  } >"$dir/seed$s.toml"
  grep -q "^seed = $s$" "$dir/seed$s.toml"
done
seq 1 16 | xargs -P 2 -I{} ./target/release/dimdem run "$dir/seed{}.toml" --out "$dir/seed{}" --quiet >/dev/null
python3 - "$dir" <<'PY'
import csv, statistics, sys
steady = []
for s in range(1, 17):
    rows = list(csv.DictReader(open(f"{sys.argv[1]}/seed{s}/history.csv")))
    v = [float(r["tau_over_sigma_n"]) for r in rows if r["stage"] == "1" and float(r["gamma"]) >= 0.8]
    steady.append(statistics.mean(v))
    print(f"seed {s:2}: steady tau/sigma_n {steady[-1]:.4f} over {len(v)} rows")
print(f"steady tau/sigma_n over 16 packings: mean {statistics.mean(steady):.4f}, standard deviation {statistics.stdev(steady):.4f}")
PY
