#!/bin/sh
# Regenerates docs/accuracy.md (issue 4): what accuracy costs in time for two paper scenes at
# test size, measured with `rmt-petsc study` against the total-Lagrangian reference solver.
#   sh scripts/accuracy.sh            (after `cargo build --release`; ~10-15 min on 2 cores)
# RANKS (default 1) sets the ranks of every run; OUT (default out/accuracy) the work directory;
# SCENES (default "beam bar disc ball ballcontact rotateadapt") which studies to (re)run; the document is assembled from
# every study present in OUT. REUSE=1 keeps complete runs already in OUT whose command line is
# unchanged (study --reuse), to re-measure after a change of quantities without re-running.
set -eu
BIN=${BIN:-target/release/rmt-petsc}
OUT=${OUT:-out/accuracy}
RANKS=${RANKS:-1}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SCOTCH_PTHREAD_NUMBER=1
SCENES=${SCENES:-beam bar disc ball ballcontact rotateadapt}
mkdir -p "$OUT" docs/accuracy
wants() { case " $SCENES " in *" $1 "*) return 0;; *) return 1;; esac; }
REUSE=${REUSE:-}
STUDY_REUSE=""; [ -n "$REUSE" ] && STUDY_REUSE="--reuse"
# a reference run: skipped with REUSE=1 when OUT already holds a complete one
reference() {
    dir=$1; shift
    if [ -n "$REUSE" ] && grep -q '"complete": *true' "$dir/summary.json" 2>/dev/null; then return 0; fi
    "$BIN" "$@" --out "$dir" -q
}

if wants beam; then
# Clamped beam under self-weight (paper §3.2, tests/cases/beam.yaml): the mid-span's lowest
# point up to just past the first maximum of the deflection (2δ in the small-deflection limit).
reference "$OUT/beam-lagrangian" tests/cases/beam.yaml --set solver.method=lagrangian --set 'mesh.cells=[100,30]'
"$BIN" study $STUDY_REUSE --case tests/cases/beam.yaml --ranks "$RANKS" \
    --ladder 'cells=[25,8],[50,15],[100,30]' \
    --quantity mid_y:min/change --reference "$OUT/beam-lagrangian" --out "$OUT/beam-cells" || true
"$BIN" study $STUDY_REUSE --case tests/cases/beam.yaml --ranks "$RANKS" --set 'mesh.cells=[50,15]' \
    --ladder 'tol=1e-2,1e-3,1e-4' \
    --quantity mid_y:min/change --reference "$OUT/beam-lagrangian" --out "$OUT/beam-tol" || true
fi

if wants bar; then
# Stretched, clamped bar (paper §3.1, tests/cases/bar.yaml, t_end shortened): the thinning,
# the top surface's final height, and the tip's final position.
reference "$OUT/bar-lagrangian" tests/cases/bar.yaml --set time.t_end=0.5 --set solver.method=lagrangian --set 'mesh.cells=[140,40]'
"$BIN" study $STUDY_REUSE --case tests/cases/bar.yaml --ranks "$RANKS" --set time.t_end=0.5 \
    --ladder 'cells=[35,10],[70,20],[140,40]' \
    --quantity top_y:final/change --quantity b_x:final/change --reference "$OUT/bar-lagrangian" --out "$OUT/bar-cells" || true
fi

if wants disc; then
# Stretch-and-release disc (paper §3.3, tests/cases/disc.yaml): its shape after the release, the
# right material point at t = 0.3 s and its largest excursion, against the Lagrangian disc.
reference "$OUT/disc-lagrangian" tests/cases/disc.yaml --set solver.method=lagrangian --set 'mesh.cells=[64,64]'
"$BIN" study $STUDY_REUSE --case tests/cases/disc.yaml --ranks "$RANKS" \
    --ladder 'cells=[16,16],[32,32],[64,64]' \
    --quantity right_x@0.3/change --quantity right_x:max/change --reference "$OUT/disc-lagrangian" --out "$OUT/disc-cells" || true
fi

if wants ball; then
# Bouncing ball (paper §3.4, tests/cases/ball.yaml; no Lagrangian reference: it has no contact):
# the largest mass drift (exact value 0; already a fraction, so scale 1) and the rebound (the
# centre at the end, relative to the 0.15 m drop), against the finest run. The interface width
# is held at 0.047 m while h shrinks: the drift is a resolution error of that interface.
"$BIN" study $STUDY_REUSE --case tests/cases/ball.yaml --ranks "$RANKS" \
    --set phase_field.width_cells=null --set phase_field.width=0.047 \
    --ladder 'cells=[32,32],[48,48],[64,64]' \
    --quantity mass_drift:max=0/1 --quantity center_y:final/0.15 --out "$OUT/ball-cells" || true
fi

if wants ballcontact; then
# The same ball with the wall contact of cases/ball_bounce.yaml (d_c = 2w = 0.094 m): the largest
# mass drift, the lowest point of the centre and the centre at the end, each relative to the drop.
"$BIN" study $STUDY_REUSE --case tests/cases/ball.yaml --ranks "$RANKS" \
    --set phase_field.width_cells=null --set phase_field.width=0.047 \
    --set 'contact={distance: 0.094, stiffness: 1.5e5}' \
    --ladder 'cells=[32,32],[48,48],[64,64]' \
    --quantity mass_drift:max=0/1 --quantity center_y:min/0.15 --quantity center_y:final/0.15 \
    --out "$OUT/ball-contact-cells" || true
fi

if wants rotateadapt; then
# The rotated disc (tests/cases/rotate.yaml: one turn, interface width 2 finest cells) on
# uniform meshes and on the adaptive mesh of the same finest cell (issue 12): a 16 × 16 base
# refined 1, 2, 3 levels around the interface, which the mesh follows round. The phase volume
# against the disc's area πr² and the ξ error (exact: the initial map) at the end.
"$BIN" study $STUDY_REUSE --case tests/cases/rotate.yaml --ranks "$RANKS" --set output.fields=false \
    --ladder 'cells=[32,32],[64,64],[128,128]' \
    --quantity phase_volume=0.0452389342/0.0452389342 --quantity xi_error_max=0 \
    --out "$OUT/rotate-uniform" || true
"$BIN" study $STUDY_REUSE --case tests/cases/rotate.yaml --ranks "$RANKS" --set output.fields=false \
    --set 'mesh.cells=[16,16]' --set 'mesh.adapt={levels: 1}' \
    --ladder 'levels:mesh.adapt.levels=1,2,3' \
    --quantity phase_volume=0.0452389342/0.0452389342 --quantity xi_error_max=0 \
    --out "$OUT/rotate-adapt-levels" || true
fi

STUDIES=""
for s in beam-cells beam-tol bar-cells disc-cells ball-cells ball-contact-cells rotate-uniform rotate-adapt-levels; do
    if [ -f "$OUT/$s/study.md" ]; then
        STUDIES="$STUDIES $s"
        cp "$OUT/$s/study.png" "docs/accuracy/$s.png"
    fi
done
{
    echo "# Accuracy and its cost"
    echo
    echo "Generated by \`sh scripts/accuracy.sh\` ($(date -u +%Y-%m-%d), $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $RANKS rank(s), on the development machine: 2 cores)."
    echo "Errors are absolute, against the total-Lagrangian reference solver (\`solver.method: lagrangian\`) on the finest mesh, except for the ball (no contact in the Lagrangian solver): its mass drift against the exact 0 and its motion against the finest run."
    echo "Wall times are each run's \`timings.total_s\`. Relative errors divide by the change the quantity measures (\`/change\`: the deflection, the elongation, the excursion) or by the stated scale; each study ends with the cheapest settings for 1 % and 0.1 %, measured where a run reached them and otherwise extrapolated along the fitted order (and marked so)."
    if [ -f docs/accuracy/notes.md ]; then echo; cat docs/accuracy/notes.md; fi
    for s in $STUDIES; do
        echo
        echo "## $s"
        echo
        echo "![work-precision $s](accuracy/$s.png)"
        echo
        cat "$OUT/$s/study.md"
    done
} > docs/accuracy.md
echo "wrote docs/accuracy.md"
