#!/usr/bin/env bash
# Prints what a sweep's parallelism costs and gains (docs/sweep.md, "Speed"):
#  - 16 runs of the paper's Fig. 1(b) scene cut to 30 ms, with --jobs 1 and --jobs 2: the speed-up;
#  - the same 16 runs through the local Slurm (scripts/slurm-local.sh; needs root and sbatch):
#    what Slurm adds to a task, (Slurm's wall - the local --jobs 2 wall) x cores / runs, both with
#    the relaxations shared (through Slurm: a relaxation array the runs' array depends on).
#
#   bench/sweep/sweep.sh [path/to/grainreel]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
grainreel=${1:-$root/build/bin/grainreel}
work=$(mktemp -d /tmp/grainreel-bench-sweep.XXXXXX)
chmod 0755 "$work"
trap 'rm -rf "$work"' EXIT
args=("$root/examples/paper/fig1b.toml" --grid material.wall.friction=0.5,1,2,5
      --grid material.particle.restitution=0.9,0.96 --seeds 1-2 --set run.duration=0.03 -q)
cores=$(nproc)

seconds() { python3 -c "import time; print(time.monotonic())"; }
runs_wall() {  # the sum of the runs' own wall seconds
  python3 - "$1" <<'PY'
import csv, sys
print(sum(float(r["wall_seconds"]) for r in csv.DictReader(open(sys.argv[1] + "/sweep.csv"))))
PY
}

declare -A took
for jobs in 1 2; do
  start=$(seconds)
  "$grainreel" sweep "${args[@]}" --jobs "$jobs" -o "$work/jobs$jobs"
  took[$jobs]=$(python3 -c "print($(seconds) - $start)")
  printf 'sweep of 16 runs, --jobs %d: %.1f s (the runs themselves: %.1f s)\n' "$jobs" "${took[$jobs]}" "$(runs_wall "$work/jobs$jobs")"
done
python3 -c "print('speed-up of --jobs 2 over --jobs 1: %.2fx' % (${took[1]} / ${took[2]}))"

# Materials only, 8 seeds: one preparation a seed, relaxed once and shared, or by every run.
materials=("$root/examples/paper/fig1b.toml" --grid material.wall.friction=0.5,2 --grid material.particle.restitution=0.9,0.96
           --seeds 1-8 --set run.duration=0.03 -q --jobs 2)
for mode in shared own; do
  extra=(); [ "$mode" = own ] && extra=(--no-shared-relax)
  start=$(seconds)
  "$grainreel" sweep "${materials[@]}" "${extra[@]}" -o "$work/materials-$mode"
  took[$mode]=$(python3 -c "print($(seconds) - $start)")
done
python3 - "$work" "${took[shared]}" "${took[own]}" <<'PY'
import csv, sys, json, glob
work, shared, own = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
runs = list(csv.DictReader(open(work + "/materials-own/sweep.csv")))
paid = sum(int(r["relax_events"]) for r in runs)
once = sum(json.load(open(f))["counters"]["events"] for f in glob.glob(work + "/materials-shared/relaxed/*.json"))
print("materials only, 4 points x 8 seeds (32 runs, 8 preparations): relaxation events %.3g when each run relaxes, "
      "%.3g shared (%.0f%% saved); %.1f s against %.1f s" % (paid, once, 100 * (1 - once / paid), shared, own))
PY

if [ "$EUID" -eq 0 ] && command -v sbatch >/dev/null; then
  export GRAINREEL_SLURM_DIR=$work/cluster GRAINREEL_SLURM_PORT=20817
  eval "$("$root/scripts/slurm-local.sh" start)"
  trap '"$root/scripts/slurm-local.sh" stop >/dev/null 2>&1; rm -rf "$work"' EXIT
  for per in 1 4; do
    start=$(seconds)
    "$grainreel" sweep "${args[@]}" -o "$work/slurm-$per" --slurm --runs-per-task "$per" >/dev/null
    while [ -n "$(squeue -h -o %i)" ]; do sleep 0.2; done
    wall=$(python3 -c "print($(seconds) - $start)")
    python3 -c "
wall, local, cores, per = $wall, ${took[2]}, $cores, $per
print('through Slurm, --runs-per-task %d: %.1f s for 16 runs on %d cores (locally, --jobs %d: %.1f s); Slurm adds %.2f s a run' %
      (per, wall, cores, cores, local, (wall - local) * cores / 16))"
  done
else
  echo "through Slurm: skipped (needs root and sbatch: scripts/setup.sh)"
fi
