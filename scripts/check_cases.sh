#!/bin/sh
# Runs every shipped case (cases/*.yaml) on 2 ranks and checks the results each states in its
# `expect:` section (issue 16, item 8): the run measures them into summary.json
# (`expectations`, each with `measured` and `pass`); this script fails (exit 1) when a case did
# not complete, states no expectations, or has one that does not hold. Exit 2: bad usage.
#
#   sh scripts/check_cases.sh                       # all cases (about 1 h on 2 quiet cores)
#   sh scripts/check_cases.sh translate_disc mms    # only these
#   ARGS="-ts_adapt_safety 0.8" RANKS=1 OUT=/tmp/s80 sh scripts/check_cases.sh bar_clamped ball_bounce
#                                                   # robustness: the same cases on another step path
#
# Environment: BIN (default target/release/rmt-petsc), RANKS (2), OUT (out/check_cases),
# MPIRUN (mpirun), NICE (e.g. `nice -n 19` on a shared machine), LIMIT_S per case (7200), ARGS
# (extra arguments for every run, e.g. PETSc options; a case that no solver object reads them
# in is refused, so name the cases they apply to).
# As root, OpenMPI needs OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 (set here if
# unset). The cases run one at a time.
set -u
cd "$(dirname "$0")/.." || exit 2
BIN=${BIN:-target/release/rmt-petsc}
RANKS=${RANKS:-2}
OUT=${OUT:-out/check_cases}
MPIRUN=${MPIRUN:-mpirun}
NICE=${NICE:-}
LIMIT_S=${LIMIT_S:-7200}
ARGS=${ARGS:-}
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1}
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
export SCOTCH_PTHREAD_NUMBER=${SCOTCH_PTHREAD_NUMBER:-1}
[ -x "$BIN" ] || { echo "check_cases: $BIN not found; run cargo build --release first" >&2; exit 2; }
command -v python3 >/dev/null || { echo "check_cases: python3 is needed to read summary.json" >&2; exit 2; }

if [ $# -gt 0 ]; then names="$*"; else
  names=$(for f in cases/*.yaml; do basename "$f" .yaml; done)
fi
failed=""
for name in $names; do
  case_file="cases/$name.yaml"
  [ -f "$case_file" ] || { echo "check_cases: no case $case_file" >&2; exit 2; }
  dir="$OUT/$name"
  start=$(date +%s)
  # shellcheck disable=SC2086
  timeout "$LIMIT_S" $NICE "$MPIRUN" -n "$RANKS" "$BIN" "$case_file" --out "$dir" -q $ARGS \
    >"$OUT.$name.log" 2>&1 || true
  secs=$(( $(date +%s) - start ))
  if python3 - "$dir/summary.json" "$name" "$secs" <<'EOF'
import json, sys
path, name, secs = sys.argv[1], sys.argv[2], sys.argv[3]
try:
    s = json.load(open(path))
except Exception as e:
    print(f"FAIL {name}: no summary.json ({e})")
    sys.exit(1)
ok = True
if not s.get("complete"):
    print(f"FAIL {name}: run incomplete: {s.get('reason')}")
    ok = False
exps = s.get("expectations") or []
if not exps:
    print(f"FAIL {name}: the case states no expectations (expect:)")
    ok = False
for e in exps:
    want = (f"{e['value']} ± {e['tolerance']}" if "value" in e
            else f"[{e.get('min', '-inf')}, {e.get('max', 'inf')}]")
    mark = "ok  " if e["pass"] else "FAIL"
    print(f"  {mark} {name}: {e['quantity']} = {e['measured']} (expected {want})")
    ok = ok and e["pass"]
print(f"{'PASS' if ok else 'FAIL'} {name} ({secs} s, {s.get('steps')} steps)")
sys.exit(0 if ok else 1)
EOF
  then :; else failed="$failed $name"; fi
done
if [ -n "$failed" ]; then
  echo "check_cases: failed:$failed (logs in $OUT.<name>.log)"
  exit 1
fi
echo "check_cases: every case met its expectations"
