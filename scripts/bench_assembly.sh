#!/usr/bin/env bash
# Residual and Jacobian assembly cost per call (issue 15, item 4), run by hand, not in CI:
# -log_view's SNESFunctionEval, SNESJacobianEval and MatSetValuesCOO per call on the stretched
# bar (tests/cases/bar.yaml in a [0,2]x[0,1] box at NX x NX/2 cells, steps of 0.01 s to T_END,
# MUMPS LU at every Newton iteration), 1 rank. Each binary of BINS runs N times, the binaries
# alternating, and the fastest of each is printed: this machine's speed varies by ±20 % from
# run to run, and alternating keeps a slow spell from favouring one binary.
#
#   scripts/bench_assembly.sh                              # target/release/rmt-petsc, N=5
#   BINS="/tmp/old/rmt-petsc target/release/rmt-petsc" N=5 scripts/bench_assembly.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BINS=${BINS:-target/release/rmt-petsc}
N=${N:-5}
NX=${NX:-128}
T_END=${T_END:-0.06}
OUT=${OUT:-out/bench-assembly}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SCOTCH_PTHREAD_NUMBER=${SCOTCH_PTHREAD_NUMBER:-1}
mkdir -p "$OUT"
: >"$OUT/runs.txt"
for i in $(seq "$N"); do
    k=0
    for bin in $BINS; do
        k=$((k + 1))
        "$bin" tests/cases/bar.yaml --set domain.upper=[2.0,1.0] --set "mesh.cells=[$NX,$((NX / 2))]" \
            --set time.dt=0.01 --set "time.t_end=$T_END" --set "output.dir=$OUT/run-$k" \
            -snes_lag_jacobian 1 -ksp_type preonly -pc_type lu -pc_factor_mat_solver_type mumps \
            -log_view ":$OUT/log-$k.txt" >"$OUT/run-$k.log" 2>&1
        # on one rank the Jacobian is summed into the AIJ matrix's values directly: no
        # MatSetValuesCOO (0 below)
        awk -v k="$k" 'BEGIN { c = 0 } $1 == "SNESFunctionEval" { r = $4 / $2; nr = $2 }
            $1 == "SNESJacobianEval" { j = $4 / $2; nj = $2 } $1 == "MatSetValuesCOO" { c = $4 / $2 }
            END { print k, r, j, c, nr, nj }' "$OUT/log-$k.txt" >>"$OUT/runs.txt"
    done
done
printf '%-40s %12s %12s %12s %6s %s\n' binary "residual s" "Jacobian s" "COO s" ratio "calls (residual, Jacobian)"
k=0
for bin in $BINS; do
    k=$((k + 1))
    awk -v k="$k" -v bin="$bin" '$1 == k { if (!n || $2 < r) r = $2; if (!n || $3 < j) j = $3;
        if (!n || $4 < c) c = $4; nr = $5; nj = $6; n++ }
        END { printf "%-40s %12.4f %12.4f %12.4f %6.2f %d, %d (fastest of %d)\n", bin, r, j, c, j / r, nr, nj, n }' \
        "$OUT/runs.txt"
done
