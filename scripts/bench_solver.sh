#!/usr/bin/env bash
# The linear solver's cost against the mesh (issue 15's benchmark), run by hand, not in CI: for
# each scene, solver configuration, size and rank count, 20 fixed BDF2 steps, with s/step,
# Newton and linear iterations per step, and the peak memory of the largest rank; then the
# fitted exponent a of s/step ∝ dofs^a (from the second size up), the speed-up of the largest
# rank count at each size, and each configuration's time against `lu`'s. Writes the table to
# OUT/table.txt and a log-log plot of s/step against dofs to OUT/work_vs_size.svg.
#
#   scripts/bench_solver.sh                       # everything below: about 1.5 h on 2 cores
#   SCENES="bar" SIZES="32 64 128" RANKS="2" CONFIGS="default lu" scripts/bench_solver.sh
#
# Scenes: bar = tests/cases/bar.yaml in a [0,2]x[0,1] box at NX x NX/2 cells, steps of 0.01 s
# (the stretched bar of issue 15's table); ball = tests/cases/ball.yaml (its [0,1]^2 box) at
# N x N cells with N = NX/sqrt(2) (the bar's cell counts), steps of 2.5e-3 s (falling, before
# contact). Configurations:
#   default      rmt-petsc's own choice for a case without solver options (README "Solvers"):
#                MUMPS's LU on a Jacobian reused across steps below 1,200,000 unknowns, the
#                field split by physics from there
#   reused-lu    the reused LU at every size (solver.preconditioning_matrix: jacobian)
#   by-count     the default with solver.rebuild_by_cost: false (the default until 2026-12-24): a
#                kept Jacobian rebuilt after 4 corrections, not when going on with it would cost
#                more than a new one (formulation §5)
#   lagged-lu    the lagged LU, the default before 2026-12-23 (GMRES on an LU rebuilt at each
#                step's first Newton iteration, lagged over 4; solver.reuse_jacobian: false)
#   split        the field split by physics at every size (solver.preconditioning_matrix:
#                condensed): (phi, xi) eliminated with block-Jacobi ILU(0), BoomerAMG on the
#                condensed velocity block
#   lu           MUMPS LU at every Newton iteration (issue 15's baseline)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/rmt-petsc}
OUT=${OUT:-out/bench-solver}
SCENES=${SCENES:-bar ball}
SIZES=${SIZES:-32 64 128 256}
RANKS=${RANKS:-1 2}
CONFIGS=${CONFIGS:-default lagged-lu lu split}
STEPS=${STEPS:-20}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SCOTCH_PTHREAD_NUMBER=${SCOTCH_PTHREAD_NUMBER:-1}
mkdir -p "$OUT"
: >"$OUT/runs.txt"

options() { # config
    case $1 in
        default) ;;
        lu) echo "-snes_lag_jacobian 1 -ksp_type preonly -pc_type lu -pc_factor_mat_solver_type mumps" ;;
        reused-lu) echo "--set solver.preconditioning_matrix=jacobian" ;;
        by-count) echo "--set solver.rebuild_by_cost=false" ;;
        lagged-lu) echo "--set solver.preconditioning_matrix=jacobian --set solver.reuse_jacobian=false" ;;
        split) echo "--set solver.preconditioning_matrix=condensed" ;;
        *) echo "unknown configuration $1 (default, by-count, reused-lu, lagged-lu, split, lu)" >&2; exit 2 ;;
    esac
}

scene_args() { # scene nx
    local nx=$2
    case $1 in
        bar) echo "tests/cases/bar.yaml --set domain.upper=[2.0,1.0] --set mesh.cells=[$nx,$((nx / 2))]" \
            "--set time.dt=0.01 --set time.t_end=$(python3 -c "print(0.01 * $STEPS)")" ;;
        ball) local n
            n=$(python3 -c "print(round($nx / 2 ** 0.5))")
            echo "tests/cases/ball.yaml --set mesh.cells=[$n,$n]" \
                "--set time.dt=2.5e-3 --set time.t_end=$(python3 -c "print(2.5e-3 * $STEPS)")" ;;
        *) echo "unknown scene $1 (bar, ball)" >&2; exit 2 ;;
    esac
}

for scene in $SCENES; do
    for config in $CONFIGS; do
        for nx in $SIZES; do
            for n in $RANKS; do
                dir="$OUT/$scene-$config-$nx-n$n"
                rm -rf "$dir"
                # shellcheck disable=SC2046
                python3 - "$dir" "$scene" "$config" "$nx" "$n" "$OUT/runs.txt" \
                    timeout 3600 mpirun -n "$n" --oversubscribe "$BIN" $(scene_args "$scene" "$nx") \
                    --set time.adaptive=false --set 'petsc={}' --set output.fields=false \
                    --out "$dir" -q $(options "$config") <<'PY'
import json, resource, subprocess, sys, time
d, scene, config, nx, n, runs = sys.argv[1:7]
t0 = time.time()
with open(f"{d}.log", "w") as log:
    rc = subprocess.run(sys.argv[7:], stdout=log, stderr=subprocess.STDOUT).returncode
wall = time.time() - t0
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024  # MiB, the largest rank
try:
    s = json.load(open(f"{d}/summary.json"))
    steps = max(s["steps"], 1)
    row = dict(scene=scene, config=config, nx=int(nx), ranks=int(n), cells=s["cells"], dofs=s["dofs"],
               steps=s["steps"], complete=s["complete"], s_per_step=s["timings"]["solve_s"] / steps,
               newton=s["newton_iterations"] / steps, linear=s["linear_iterations"] / steps,
               builds=(s.get("jacobian_builds") if s.get("jacobian_builds") is not None
                       else s["newton_iterations"]) / steps,
               peak_mib=peak, wall=wall)
except Exception as e:  # no summary: the run did not start
    row = dict(scene=scene, config=config, nx=int(nx), ranks=int(n), complete=False, error=str(e), wall=wall)
if rc != 0:
    row["complete"] = False
print(json.dumps(row), file=open(runs, "a"))
if "dofs" in row:
    print(f"{scene:5s} {config:12s} {row['cells']:7d} cells {row['dofs']:7d} dofs n={n}  "
          f"{row['s_per_step']:8.3f} s/step  {row['newton']:5.2f} Newton/step  {row['builds']:5.2f} Jacobians/step  "
          f"{row['linear']:7.1f} linear/step  "
          f"{peak:7.0f} MiB  {'complete' if row['complete'] else 'INCOMPLETE (' + d + '.log)'}", flush=True)
else:
    print(f"{scene:5s} {config:12s} nx={nx} n={n}: failed ({row['error']}; {d}.log)", flush=True)
PY
            done
        done
    done
done

python3 - "$OUT" <<'PY'
import json, math, sys
out = sys.argv[1]
rows = [json.loads(l) for l in open(f"{out}/runs.txt")]
ok = [r for r in rows if r.get("complete") and "dofs" in r]
lines = ["scene config       ranks    cells     dofs  s/step  Newton/step  Jacobians/step  linear/step  peak MiB",
         "----- ------------ ----- -------- -------- ------- ------------ --------------- ------------ ---------"]
for r in sorted(ok, key=lambda r: (r["scene"], r["config"], r["ranks"], r["dofs"])):
    lines.append(f"{r['scene']:5s} {r['config']:12s} {r['ranks']:5d} {r['cells']:8d} {r['dofs']:8d} "
                 f"{r['s_per_step']:7.3f} {r['newton']:12.2f} {r.get('builds', r['newton']):15.2f} {r['linear']:12.1f} "
                 f"{r['peak_mib']:9.0f}")
lines.append("")
groups = {}
for r in ok:
    groups.setdefault((r["scene"], r["config"], r["ranks"]), []).append(r)
for (scene, config, ranks), g in sorted(groups.items()):
    g = sorted(g, key=lambda r: r["dofs"])[1:]  # from the second size up (the smallest is all overhead)
    if len(g) >= 2:
        xs = [math.log(r["dofs"]) for r in g]
        ys = [math.log(r["s_per_step"]) for r in g]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        a = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        lines.append(f"{scene} {config} n={ranks}: s/step ~ dofs^{a:.2f} ({g[0]['dofs']} to {g[-1]['dofs']} dofs)")
by = {(r["scene"], r["config"], r["ranks"], r["nx"]): r for r in ok}
ranks = sorted({r["ranks"] for r in ok})
for (scene, config, n, nx), r in sorted(by.items()):
    if n == ranks[-1] and len(ranks) > 1 and (scene, config, ranks[0], nx) in by:
        one = by[(scene, config, ranks[0], nx)]
        lines.append(f"{scene} {config} {r['cells']} cells: {n} ranks {one['s_per_step'] / r['s_per_step']:.2f}x "
                     f"faster than {ranks[0]}")
    if config != "lu" and (scene, "lu", n, nx) in by:
        lu = by[(scene, "lu", n, nx)]
        lines.append(f"{scene} {config} {r['cells']} cells n={n}: {r['s_per_step'] / lu['s_per_step']:.2f}x the "
                     f"time per step of lu")
failed = [r for r in rows if not (r.get("complete") and "dofs" in r)]
for r in failed:
    lines.append(f"not complete: {r['scene']} {r['config']} nx={r['nx']} n={r['ranks']}")
text = "\n".join(lines)
print("\n" + text)
open(f"{out}/table.txt", "w").write(text + "\n")
# log-log plot, one line per scene/config/ranks
W, H, M = 640, 420, 60
if ok:
    lx = [math.log10(r["dofs"]) for r in ok]; ly = [math.log10(r["s_per_step"]) for r in ok]
    x0, x1 = math.floor(min(lx)), math.ceil(max(lx)); y0, y1 = math.floor(min(ly)), math.ceil(max(ly))
    px = lambda v: M + (v - x0) / max(x1 - x0, 1e-9) * (W - 2 * M)
    py = lambda v: H - M + (v - y0) / max(y1 - y0, 1e-9) * -(H - 2 * M)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f"]
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="11">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<text x="{W/2}" y="{H-15}" text-anchor="middle">dofs</text>',
           f'<text x="15" y="{H/2}" transform="rotate(-90 15 {H/2})" text-anchor="middle">s per step</text>']
    for e in range(x0, x1 + 1):
        svg.append(f'<line x1="{px(e)}" y1="{M}" x2="{px(e)}" y2="{H-M}" stroke="#ddd"/>'
                   f'<text x="{px(e)}" y="{H-M+15}" text-anchor="middle">1e{e}</text>')
    for e in range(y0, y1 + 1):
        svg.append(f'<line x1="{M}" y1="{py(e)}" x2="{W-M}" y2="{py(e)}" stroke="#ddd"/>'
                   f'<text x="{M-5}" y="{py(e)+4}" text-anchor="end">1e{e}</text>')
    for k, (key, g) in enumerate(sorted(groups.items())):
        g = sorted(g, key=lambda r: r["dofs"]); c = colors[k % len(colors)]
        pts = " ".join(f"{px(math.log10(r['dofs'])):.1f},{py(math.log10(r['s_per_step'])):.1f}" for r in g)
        svg.append(f'<polyline points="{pts}" fill="none" stroke="{c}" stroke-width="1.5"/>')
        svg.append(f'<text x="{W-M+5-140}" y="{M+14*k}" fill="{c}">{key[0]} {key[1]} n={key[2]}</text>')
    svg.append("</svg>")
    open(f"{out}/work_vs_size.svg", "w").write("\n".join(svg))
    print(f"\nplot: {out}/work_vs_size.svg; table: {out}/table.txt")
PY
