#!/usr/bin/env bash
# Run one shard of a quadgait sweep as one task of a Slurm job array; the array's tasks together
# run every trial once (task ID runs shard ID+1 of COUNT: the trials with index % COUNT == ID).
#
# Submit, from the repository (paths below must be the same on the compute nodes, e.g. a shared
# file system; give absolute paths or paths relative to the submit folder):
#
#   SWEEP=scenarios/sweeps/headings.toml OUT=$PWD/out/sweep_headings QUADGAIT=$PWD/target/release/quadgait \
#     sbatch --array=0-7 --cpus-per-task=4 scripts/slurm-sweep.sh
#
# (sbatch passes the submitting shell's environment on by default)
# or with arguments instead of the environment: sbatch --array=0-7 scripts/slurm-sweep.sh SWEEP OUT.
# The array must be 0-(N-1) with step 1 (a limit such as --array=0-7%4 is fine): N shards, task
# IDs 0..N-1. Each task writes $OUT/shard_$ID (results.csv of its trials, trials/NNN) and runs
# --cpus-per-task trials at a time (1 without it). The binary is $QUADGAIT, else quadgait on PATH.
#
# Collect afterwards (every shard's trials/NNN into one results.csv and results.png, exit 1 and
# the names of the trials no shard ran when some are missing):
#
#   quadgait sweep "$SWEEP" --collect "$OUT"/shard_* --out "$OUT"
#
# or as a job that waits for the array (afterany: collect also when some tasks failed):
#
#   jid=$(sbatch --parsable --array=0-7 scripts/slurm-sweep.sh "$SWEEP" "$OUT")
#   sbatch --dependency=afterany:$jid --wrap "quadgait sweep $SWEEP --collect $OUT/shard_* --out $OUT"
#
# Outside Slurm (a test, a workstation) it runs directly when srun is not on PATH:
#   SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=3 scripts/slurm-sweep.sh SWEEP OUT
#
#SBATCH --job-name=quadgait-sweep
#SBATCH --ntasks=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

die() {
  echo "slurm-sweep.sh: $*" >&2
  exit 2
}

SWEEP="${1:-${SWEEP:-}}"
OUT="${2:-${OUT:-}}"
[ -n "$SWEEP" ] || die "no sweep file: set SWEEP or pass it as the first argument (usage: slurm-sweep.sh SWEEP OUT)"
[ -n "$OUT" ] || die "no output folder: set OUT or pass it as the second argument (usage: slurm-sweep.sh SWEEP OUT)"
ID="${SLURM_ARRAY_TASK_ID:-}"
COUNT="${SLURM_ARRAY_TASK_COUNT:-}"
[ -n "$ID" ] || die "SLURM_ARRAY_TASK_ID is not set: submit as a job array (sbatch --array=0-N ...)"
[ -n "$COUNT" ] || die "SLURM_ARRAY_TASK_COUNT is not set: submit as a job array (sbatch --array=0-N ...)"
[[ "$ID" =~ ^[0-9]+$ && "$COUNT" =~ ^[0-9]+$ ]] ||
  die "SLURM_ARRAY_TASK_ID ($ID) and SLURM_ARRAY_TASK_COUNT ($COUNT) must be whole numbers"
[ "$ID" -lt "$COUNT" ] ||
  die "task ID $ID is not below the task count $COUNT: the array must be 0-$((COUNT - 1)) with step 1"

QUADGAIT="${QUADGAIT:-$(command -v quadgait || true)}"
[ -n "$QUADGAIT" ] && [ -x "$QUADGAIT" ] ||
  die "no quadgait binary: set QUADGAIT=/path/to/quadgait or put quadgait on PATH"

CPUS="${SLURM_CPUS_PER_TASK:-1}"
cmd=("$QUADGAIT" sweep "$SWEEP" --shard "$((ID + 1))/$COUNT" --out "$OUT/shard_$ID" --jobs "$CPUS")
echo "slurm-sweep.sh: task $ID of $COUNT: ${cmd[*]}" >&2
if command -v srun >/dev/null 2>&1; then
  # One task on this job's CPUs (srun does not inherit --cpus-per-task from sbatch since Slurm 22.05).
  exec srun --ntasks=1 --cpus-per-task="$CPUS" "${cmd[@]}"
else
  exec "${cmd[@]}"
fi
