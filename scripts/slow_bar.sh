#!/usr/bin/env bash
# Issue 13's slowly stretched bar (docs/accuracy.md, "The slowly stretched bar"): the Eulerian
# and the Lagrangian solver at h = 1/32 and 1/64 (2 ranks), and the Eulerian one with the
# background's viscosity 10x lower; λ₂ at mid-length from material points on the centre-line
# pair (top/bottom, ±0.025 m) and on the surfaces (stop/sbot), against the exact plane-strain
# uniaxial λ₂(λ₁) of formulation §9, at t = 1 and 2 s, and the largest J_dev_max.
#
#   scripts/slow_bar.sh          # about 1.5 min
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/rmt-petsc}
OUT=${OUT:-out/slow-bar}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SCOTCH_PTHREAD_NUMBER=${SCOTCH_PTHREAD_NUMBER:-1}
CASE=docs/accuracy/slow_bar.yaml
runs=()
run() { # name [--set ...]
    local name=$1; shift
    timeout 1800 mpirun -n 2 "$BIN" "$CASE" -q --out "$OUT/$name" "$@" >"$OUT/$name.log" 2>&1 ||
        { echo "$name failed: $OUT/$name.log" >&2; exit 1; }
    runs+=("$OUT/$name")
}
mkdir -p "$OUT"
run eulerian-32
run lagrangian-32 --set solver.method=lagrangian
run eulerian-64 --set 'mesh.cells=[96,32]'
run lagrangian-64 --set solver.method=lagrangian --set 'mesh.cells=[96,32]'
run eulerian-32-mu1e-3 --set background.viscosity=1e-3
python3 - "${runs[@]}" <<'PY'
import csv, sys
G, K = 1.0, 100.0
def exact(l1):  # plane-strain uniaxial: σ₂₂ = G J^{-5/3}(λ₂² − (λ₁² + λ₂² + 1)/3) + κ(J − 1) = 0
    f = lambda l2: G * (l1 * l2) ** (-5 / 3) * (l2 ** 2 - (l1 ** 2 + l2 ** 2 + 1) / 3) + K * (l1 * l2 - 1)
    l2 = 1.0
    for _ in range(50):
        l2 -= f(l2) / ((f(l2 + 1e-7) - f(l2)) / 1e-7)
    return l2
for d in sys.argv[1:]:
    rows = list(csv.DictReader(open(f"{d}/diagnostics.csv")))
    parts = []
    for t in (1.0, 2.0):
        r = min(rows, key=lambda r: abs(float(r["t"]) - t))
        l1 = (float(r["b_x"]) - float(r["a_x"])) / 0.3
        ex = exact(l1)
        inner = (float(r["top_y"]) - float(r["bottom_y"])) / 0.05
        surf = (float(r["stop_y"]) - float(r["sbot_y"])) / 0.0998
        parts.append(f"t={float(r['t']):.2f}: λ₁ {l1:.4f}, λ₂ {100 * (inner / ex - 1):+.3f} % "
                     f"(surfaces {100 * (surf / ex - 1):+.3f} %)")
    jd = max(float(r["J_dev_max"]) for r in rows)
    print(f"{d.split('/')[-1]:20s} {len(rows):4d} steps  " + "; ".join(parts) + f"; J_dev_max {jd:.4f}")
PY
