#!/bin/bash
# rmt-petsc as a Slurm job chain (README "Running on a cluster").
#
# Submit:   CASE=cases/bar_clamped.yaml OUT=$SCRATCH/bar sbatch scripts/slurm/rmt-petsc.sbatch
#
# Each job runs the case (the first) or continues it from its last checkpoint (`--restart OUT`,
# on whatever number of tasks this job has). Slurm sends SIGUSR1 to this script (`B:`) a margin
# before the time limit; the script forwards it to the launcher, which forwards it to the ranks;
# rmt-petsc ends after its current step with a checkpoint and exit code 1, and this script
# submits itself again. The chain ends when the case is complete (exit 0), when a run fails
# for another reason (its exit code), or after MAX_CHAIN jobs.
#
# Set the margin larger than one step plus one checkpoint of your case (both are in the log).
#SBATCH --job-name=rmt-petsc
#SBATCH --ntasks=4
#SBATCH --time=02:00:00
#SBATCH --signal=B:USR1@300
#SBATCH --open-mode=append
#SBATCH --output=rmt-petsc-%x-%j.log

set -u
CASE=${CASE:?set CASE to the case file}
OUT=${OUT:?set OUT to the output directory (the checkpoints go to OUT/checkpoint)}
RMT_PETSC=${RMT_PETSC:-rmt-petsc}
# The launcher: srun on a cluster; `mpirun -n N` also forwards SIGUSR1 and SIGTERM to the ranks.
LAUNCH=${LAUNCH:-srun}
CHAIN=${CHAIN:-0}
MAX_CHAIN=${MAX_CHAIN:-20}
SBATCH=${SBATCH:-sbatch}
SCRIPT=${SCRIPT:-$0}

child=
forward() {
    echo "rmt-petsc job chain: $1 received, forwarding to the run (pid $child)"
    [ -n "$child" ] && kill -"$1" "$child" 2>/dev/null
}
# SIGUSR1 is the warning to use with mpirun: Open MPI's mpirun forwards it as it is, but follows a
# SIGTERM or SIGINT it forwards with SIGKILL after 1 s (odls_base_sigkill_timeout).
trap 'forward USR1' USR1
trap 'forward TERM' TERM
trap 'forward INT' INT

if [ -f "$OUT/checkpoint/latest" ]; then
    echo "rmt-petsc job chain $CHAIN: continuing $CASE from $OUT/checkpoint/$(cat "$OUT/checkpoint/latest")"
    args=("$CASE" --restart "$OUT" -q)
else
    echo "rmt-petsc job chain $CHAIN: starting $CASE into $OUT"
    args=("$CASE" --out "$OUT" -q)
fi
# shellcheck disable=SC2086  # LAUNCH is a command with its arguments
$LAUNCH "$RMT_PETSC" "${args[@]}" "$@" &
child=$!
# `wait` returns early when a trapped signal arrives: wait until the run itself has ended
code=0
while :; do
    wait "$child"
    code=$?
    kill -0 "$child" 2>/dev/null || break
done

if [ "$code" -eq 0 ]; then
    echo "rmt-petsc job chain $CHAIN: complete"
    exit 0
fi
if [ "$code" -eq 1 ] && grep -q '"reason": "interrupted by' "$OUT/summary.json" 2>/dev/null; then
    if [ "$CHAIN" -ge "$MAX_CHAIN" ]; then
        echo "rmt-petsc job chain $CHAIN: interrupted, but MAX_CHAIN=$MAX_CHAIN jobs have run; continue by hand with --restart $OUT"
        exit 1
    fi
    echo "rmt-petsc job chain $CHAIN: interrupted with a checkpoint; submitting job $((CHAIN + 1))"
    $SBATCH --export=ALL,CHAIN=$((CHAIN + 1)),CASE="$CASE",OUT="$OUT" "$SCRIPT" "$@" || exit 1
    exit 0
fi
echo "rmt-petsc job chain $CHAIN: the run failed (exit code $code; see $OUT/summary.json); not resubmitted"
exit "$code"
