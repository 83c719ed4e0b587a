#!/usr/bin/env bash
# Adaptive against uniform at the same finest cell (issue 12's benchmark), side by side in one
# run on RANKS ranks (default 2): for each scene, the uniform case and its adaptive variant,
# with wall time, steps, cells (adaptive: at the end and the largest), adaptations and their
# cost, and the scene's error measure.
#
#   scripts/adapt_bench.sh [SCENE ...]      scenes: translate rotate ball ballfine ball96 ball192
#                                           bar necking beam stiff (the solid scenes also run the
#                                           Lagrangian reference and print each run's error
#                                           against it: the beams' on a converged mesh, the bars'
#                                           on the case's; default: translate rotate ball96 ball192)
#   RANKS=2 OUT=out/adapt-bench EXTRA="--set time.t_end=0.2" scripts/adapt_bench.sh ball
#
# Prints one line per run and a ratio line per scene. Needs a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/rmt-petsc}
RANKS=${RANKS:-2}
OUT=${OUT:-out/adapt-bench}
EXTRA=${EXTRA:-}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SCOTCH_PTHREAD_NUMBER=${SCOTCH_PTHREAD_NUMBER:-1}
scenes=("$@")
[ ${#scenes[@]} -eq 0 ] && scenes=(translate rotate ball96 ball192)

run() { # name case [--set ...]
    local name=$1 dir="$OUT/$1" case=$2
    shift 2
    # a failed run must not leave the last run's numbers for `ratio` and `versus` to read
    rm -rf "$dir" "$dir.bench.json"
    # shellcheck disable=SC2086
    timeout 3600 mpirun -n "$RANKS" --oversubscribe "$BIN" "$case" --out "$dir" -q "$@" $EXTRA >"$dir.log" 2>&1 || true
    python3 - "$dir" "$name" <<'PY'
import csv, json, sys
d, name = sys.argv[1], sys.argv[2]
try:
    s = json.load(open(f"{d}/summary.json"))
    rows = list(csv.DictReader(open(f"{d}/diagnostics.csv")))
except Exception as e:
    print(f"{name:28s} failed: {e}"); sys.exit(0)
last = rows[-1]
err = {}
if "mass_drift" in last:
    err["max_mass_drift"] = max(float(r["mass_drift"]) for r in rows)
if "xi_error_max" in last:
    err["xi_error_max"] = float(last["xi_error_max"])
    v0 = float(rows[0]["phase_volume"]); err["volume_change"] = abs(float(last["phase_volume"]) - v0) / v0
a = s.get("adaptations") or {}
cells = max(int(float(r.get("cells", s["cells"]))) for r in rows)
# the scene's result (a material point's extreme), beside its error
for col, stat in (("center_y", min), ("mid_y", min)):
    if col in last:
        vals = [float(r[col]) for r in rows if r[col] not in ("", "nan")]
        if vals:
            err[f"{stat.__name__}_{col}"] = stat(vals)
# the solid scenes' results, compared with the Lagrangian reference by `versus`
val = {}
def col(c):
    return [float(r[c]) for r in rows if r.get(c) not in (None, "", "nan")]
if col("mid_y"):
    val["deflection"] = col("mid_y")[0] - min(col("mid_y"))  # the beams: mid-span, from its start
if col("top_y") and col("bottom_y"):
    val["thickness"] = float(last["top_y"]) - float(last["bottom_y"])
for c in ("tip_x", "right_x"):
    if col(c):
        val[c] = float(last[c])
print(f"{name:28s} complete={s['complete']!s:5s} wall={s['timings']['total_s']:8.1f}s steps={s['steps']:5d} "
      f"cells_max={cells:7d} adaptations={a.get('count', 0):4d} adapt_s={a.get('total_s', 0.0):6.2f} "
      + " ".join(f"{k}={v:.3e}" for k, v in {**err, **val}.items()))
json.dump({"wall": s['timings']['total_s'], "steps": s['steps'], "err": err, "val": val,
           "adapt_per_step": (a.get('total_s', 0.0) / max(a.get('count', 1), 1)) / (s['timings']['solve_s'] / max(s['steps'], 1))},
          open(f"{d}.bench.json", "w"))
PY
}

ratio() { # uniform adaptive
    python3 - "$OUT/$1.bench.json" "$OUT/$2.bench.json" <<'PY'
import json, sys
try:
    u, a = (json.load(open(p)) for p in sys.argv[1:3])
except Exception:
    sys.exit(0)
errs = " ".join(f"{k} {a['err'][k] / u['err'][k]:.4f}x" for k in u["err"] if u["err"][k] and k in a["err"])
print(f"  -> adaptive/uniform: wall {a['wall'] / u['wall']:.3f} (speed-up {u['wall'] / a['wall']:.1f}x), "
      f"error ratio {errs}; one adaptation costs {a['adapt_per_step']:.2f} steps")
PY
}

versus() { # reference run ...: each run's results against the reference's (relative)
    python3 - "$OUT" "$@" <<'PY'
import json, sys
out, ref, names = sys.argv[1], sys.argv[2], sys.argv[3:]
try:
    r = json.load(open(f"{out}/{ref}.bench.json"))["val"]
except Exception:
    sys.exit(0)
for n in names:
    try:
        v = json.load(open(f"{out}/{n}.bench.json"))["val"]
    except Exception:
        continue
    # the thickness as its change from 0.1 m (the thinning), the rest as they are
    rel = {}
    for k in r:
        if k in v:
            a, b = (0.1 - v[k], 0.1 - r[k]) if k == "thickness" else (v[k], r[k])
            rel["thinning" if k == "thickness" else k] = (a - b) / b
    print(f"  {n} against {ref}: " + " ".join(f"{k} {x:+.3%}" for k, x in rel.items()))
PY
}

mkdir -p "$OUT"
for s in "${scenes[@]}"; do
    case $s in
        # the shipped uniform ball (48²) against 12² + 2 levels
        ball) run ball-uniform cases/ball_bounce.yaml
              run ball-adapt cases/ball_bounce_adapt.yaml --set 'mesh.adapt={levels: 2, buffer: 4}'
              ratio ball-uniform ball-adapt ;;
        # the shipped adaptive ball (12² + 3 levels, finest 1/96) against the uniform 96²
        ballfine) run ballfine-uniform cases/ball_bounce.yaml --set 'mesh.cells=[96,96]'
              run ballfine-adapt cases/ball_bounce_adapt.yaml
              ratio ballfine-uniform ballfine-adapt ;;
        # the ball with an interface that narrows with the finest cell (w = 2.25 cells, as the
        # shipped ball's at 48²) to the end of its first contact (t = 0.15 s)
        ball96) run ball96-uniform cases/ball_bounce.yaml --set 'mesh.cells=[96,96]' \
                  --set 'phase_field={width_cells: 2.25}' --set time.t_end=0.15
              run ball96-adapt cases/ball_bounce_adapt.yaml --set 'phase_field={width_cells: 2.25}' \
                  --set time.t_end=0.15
              ratio ball96-uniform ball96-adapt ;;
        ball192) run ball192-uniform cases/ball_bounce.yaml --set 'mesh.cells=[192,192]' \
                  --set 'phase_field={width_cells: 2.25}' --set time.t_end=0.15
              run ball192-adapt cases/ball_bounce_adapt.yaml --set 'phase_field={width_cells: 2.25}' \
                  --set 'mesh.adapt={levels: 4, buffer: 6}' --set time.t_end=0.15
              ratio ball192-uniform ball192-adapt ;;
        rotate) run rotate-uniform cases/rotate_disc.yaml; run rotate-adapt cases/rotate_disc_adapt.yaml
              ratio rotate-uniform rotate-adapt ;;
        translate) run translate-uniform cases/translate_disc.yaml; run translate-adapt cases/translate_disc_adapt.yaml
              ratio translate-uniform translate-adapt ;;
        # the solid scenes with their interior at the finest level (bending and thinning need
        # cells through the thickness), against the Lagrangian reference solver
        bar) run bar-uniform cases/bar_clamped.yaml; run bar-adapt cases/bar_clamped_adapt.yaml
              run bar-lagrangian cases/bar_clamped.yaml --set solver.method=lagrangian
              ratio bar-uniform bar-adapt; versus bar-lagrangian bar-uniform bar-adapt ;;
        necking) run necking-uniform cases/bar_necking.yaml; run necking-adapt cases/bar_necking_adapt.yaml
              run necking-lagrangian cases/bar_necking.yaml --set solver.method=lagrangian
              ratio necking-uniform necking-adapt; versus necking-lagrangian necking-uniform necking-adapt ;;
        # the shipped adaptive beam has its interface at 1/200: the uniform mesh of that cell
        beam) run beam-uniform cases/beam_gravity.yaml --set 'mesh.cells=[200,60]'
              run beam-adapt cases/beam_gravity_adapt.yaml
              # the reference on its finest mesh and tight tolerances, to past the first
              # maximum (docs/accuracy.md, "The beams against a converged reference")
              run beam-lagrangian cases/beam_gravity.yaml --set solver.method=lagrangian \
                  --set 'mesh.cells=[400,120]' --set time.rtol=1e-6 --set time.atol=1e-7 --set time.t_end=0.08
              ratio beam-uniform beam-adapt; versus beam-lagrangian beam-uniform beam-adapt ;;
        # the adaptive stiff beam (1/128 in its beam and band) against the uniform 256 x 64,
        # both without the interface viscosity (the adaptive case turns it off; its comment says why)
        stiff) run stiff-uniform tests/cases/beam_stiff.yaml --set 'mesh.cells=[256,64]' \
                  --set background.interface_viscosity=0.0
              run stiff-adapt cases/beam_stiff_adapt.yaml
              run stiff-lagrangian tests/cases/beam_stiff.yaml --set solver.method=lagrangian --set 'mesh.cells=[256,64]'
              ratio stiff-uniform stiff-adapt; versus stiff-lagrangian stiff-uniform stiff-adapt ;;
        *) echo "unknown scene $s (translate rotate ball ballfine ball96 ball192 bar necking beam stiff)" >&2; exit 2 ;;
    esac
done
