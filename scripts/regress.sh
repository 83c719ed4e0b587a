#!/usr/bin/env bash
# Run every shipped case and every test case with one binary and keep their diagnostics.csv;
# with two result folders, compare them column by column (wall_s excluded).
#
#   sh scripts/regress.sh run BIN OUTDIR [CASE...]   # default: cases/*.yaml tests/cases/*.yaml
#   sh scripts/regress.sh compare OLD NEW [RTOL]     # default RTOL 1e-10
#
# RANKS (default 1) sets the rank count; EXTRA adds arguments to every run (e.g.
# EXTRA="--set solver.method=lagrangian"), and TAG is appended to the result names.
#
# A case that fails to run on both sides counts as equal when both fail the same way (exit code).
set -u
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SCOTCH_PTHREAD_NUMBER=1
mode=${1:?run or compare}
case "$mode" in
run)
  bin=${2:?binary}; out=${3:?output folder}; shift 3
  mkdir -p "$out"
  cases=("$@"); [ ${#cases[@]} -eq 0 ] && cases=(cases/*.yaml tests/cases/*.yaml)
  for c in "${cases[@]}"; do
    name=$(echo "$c" | tr '/' '_' | sed 's/\.yaml$//')${TAG:-}
    start=$(date +%s.%N)
    timeout 1800 mpirun -n "${RANKS:-1}" "$bin" -q "$c" --out "$out/$name" ${EXTRA:-} >"$out/$name.log" 2>&1
    rc=$?
    echo "$rc" >"$out/$name.rc"
    printf '%-40s exit %s  %6.1f s\n' "$c" "$rc" "$(echo "$(date +%s.%N) - $start" | bc)"
  done
  ;;
compare)
  old=${2:?old folder}; new=${3:?new folder}; rtol=${4:-1e-10}
  python3 - "$old" "$new" "$rtol" <<'PY'
import csv, glob, math, os, sys
old, new, rtol = sys.argv[1], sys.argv[2], float(sys.argv[3])
bad = 0
for rcf in sorted(glob.glob(os.path.join(old, "*.rc"))):
    name = os.path.basename(rcf)[:-3]
    rc_old = open(rcf).read().strip()
    nrc = os.path.join(new, name + ".rc")
    if not os.path.exists(nrc):
        print(f"{name}: missing in {new}"); bad += 1; continue
    rc_new = open(nrc).read().strip()
    a = os.path.join(old, name, "diagnostics.csv"); b = os.path.join(new, name, "diagnostics.csv")
    if rc_old != rc_new:
        print(f"{name}: exit {rc_old} -> {rc_new}"); bad += 1; continue
    if not os.path.exists(a):
        print(f"{name}: no diagnostics on either side (exit {rc_old})" if not os.path.exists(b) else f"{name}: diagnostics only in new")
        bad += os.path.exists(b); continue
    ra = list(csv.DictReader(open(a))); rb = list(csv.DictReader(open(b)))
    cols = [c for c in (ra[0].keys() if ra else []) if c != "wall_s"]
    if len(ra) != len(rb) or (rb and [c for c in rb[0].keys() if c != "wall_s"] != cols):
        print(f"{name}: {len(ra)} rows -> {len(rb)} rows, or other columns"); bad += 1; continue
    worst, where, identical = 0.0, "", True
    for i, (x, y) in enumerate(zip(ra, rb)):
        for c in cols:
            if x[c] != y[c]: identical = False
            # an empty field is a missing value (a material point not found)
            u, v = (float(s) if s != "" else math.nan for s in (x[c], y[c]))
            if math.isnan(u) and math.isnan(v): continue
            d = abs(u - v) / max(abs(u), abs(v), 1e-300) if u != v else 0.0
            if d > worst: worst, where = d, f"row {i} {c}"
    status = "bit-identical" if identical else f"max rel diff {worst:.2e} ({where})"
    ok = identical or worst <= rtol
    bad += not ok
    print(f"{name:40s} {len(ra):5d} rows  {status}{'' if ok else '  FAIL'}")
print("all equal" if bad == 0 else f"{bad} differ")
sys.exit(1 if bad else 0)
PY
  ;;
*) echo "usage: regress.sh run BIN OUT [CASE...] | compare OLD NEW [RTOL]" >&2; exit 2 ;;
esac
