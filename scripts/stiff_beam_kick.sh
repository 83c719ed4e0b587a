#!/usr/bin/env bash
# Issue 13 items 1 and 2: why the step collapses and Newton fails on the stiff beam
# (tests/cases/beam_stiff.yaml). Runs the case at a fixed step of 5e-4 s to t = 0.07 s (1 rank, frames
# every step) and reads fields.h5: for the column of cells at mid-span (x = 1) under the beam, the
# cells' J and mean φ and the nodes' v_y; then, per field, the node with the largest third time
# derivative (what BDF2's error estimate measures; v weighed by ρ_s/ρ) before and after the event.
# docs/accuracy.md "The stiff beam: what sets its step" reads its output.
#
#   scripts/stiff_beam_kick.sh          # about 30 s
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/rmt-petsc}
OUT=${OUT:-out/stiff-beam-kick}
PYTHON=${PYTHON:-python3}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SCOTCH_PTHREAD_NUMBER=${SCOTCH_PTHREAD_NUMBER:-1}
mkdir -p "$OUT"
timeout 900 mpirun -n 1 "$BIN" tests/cases/beam_stiff.yaml -q --out "$OUT/run" \
    --set time.adaptive=false --set time.dt=5e-4 --set time.t_end=0.07 --set output.interval=5e-4 \
    >"$OUT/run.log" 2>&1 || { echo "the run failed: $OUT/run.log" >&2; exit 1; }
"$PYTHON" - "$OUT/run/fields.h5" <<'PY'
import sys
import h5py
import numpy as np
f = h5py.File(sys.argv[1], "r")
t = f["time"][:].ravel()
X = f["geometry/vertices"][:]
cells = f["viz/topology/cells"][:]
J = f["cell_fields/cellfields_J"][:]
phi = f["vertex_fields/fields_phi"][:]
v = f["vertex_fields/fields_v"][:]
xi = f["vertex_fields/fields_xi"][:]
H = f["vertex_fields/fields_H"][:]
H = H[..., 0] if H.ndim == 3 else H
rho_s, rho_b = 10.0, 0.01  # tests/cases/beam_stiff.yaml: ρ_s, and the default ρ_b = 1e-3 ρ_s
centre = X[cells].mean(axis=1)
col = sorted({round(c[1], 6) for c in centre if abs(c[0] - 1.0) < 0.02 and 0.05 < c[1] < 0.22})
cid = [min((i for i in range(len(centre)) if abs(centre[i, 0] - 1.0) < 0.02 and abs(centre[i, 1] - y) < 1e-6),
           key=lambda i: centre[i, 0]) for y in col]
nodes = sorted((i for i in range(len(X)) if abs(X[i, 0] - 1.0) < 1e-9 and 0.05 < X[i, 1] < 0.22), key=lambda i: X[i, 1])
print("mid-span column under the beam: cell J (mean φ) and node v_y")
print("t [s]   " + " ".join(f"cell y={y:.3f}  " for y in col) + "| " + " ".join(f"v_y({X[i, 1]:.3f})" for i in nodes))
for k in range(0, len(t), 4):
    cj = " ".join(f"{J[k, c]:.3f} ({phi[k, cells[c]].mean():.3f})" for c in cid)
    print(f"{t[k]:.4f}  {cj} | " + " ".join(f"{v[k, i, 1]:+9.3f}" for i in nodes))
dt = t[1] - t[0]
rho = H * rho_s + (1 - H) * rho_b
print("\nlargest third time derivative per field (v weighed by rho_s/rho), and where")
for name, a in (("v", v), ("xi", xi), ("phi", phi[..., None])):
    d3 = np.abs(a[3:] - 3 * a[2:-1] + 3 * a[1:-2] - a[:-3]).max(axis=2) / dt ** 3
    if name == "v":
        d3 = d3 * rho[1:-2] / rho_s
    for lo, hi in ((0.01, 0.04), (0.045, 0.07)):
        ks = [k for k in range(len(d3)) if lo <= t[k + 1] <= hi]
        k = max(ks, key=lambda k: d3[k].max())
        i = d3[k].argmax()
        print(f"  {name:3s} t in [{lo}, {hi}]: {d3[k, i]:.2e} at t = {t[k + 1]:.4f}, x = ({X[i, 0]:.3f}, {X[i, 1]:.3f}),"
              f" phi = {phi[k + 1, i]:.3f}, H = {H[k + 1, i]:.1e}")
PY
