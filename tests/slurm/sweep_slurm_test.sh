#!/usr/bin/env bash
# grainreel sweep through a real Slurm on localhost (scripts/slurm-local.sh): a 2 x 2 x 2-seed
# sweep as a job array after a relaxation array (one task a shared preparation) and with a gather
# job; one task is cancelled while it runs (scancel: SIGTERM,
# so the run writes its checkpoint), `grainreel sweep --resume DIR --slurm` submits only what is
# not complete, and the gathered sweep.csv equals the same sweep run locally (where the runs of a
# preparation share its relaxation), column for column except the wall-clock timings and the
# bookkeeping of checkpoints and relaxed states. Then a grainreel tradeoff through the same cluster.
#
# usage: sweep_slurm_test.sh path/to/grainreel path/to/slurm-local.sh path/to/scene.toml
set -euo pipefail
grainreel=${1:?usage: $0 grainreel slurm-local.sh scene.toml}
cluster_script=${2:?}
scene=${3:?}
same_table=$(dirname "$0")/../common/same_table.py

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
[ "$EUID" -eq 0 ] || fail "must run as root: slurmd starts the jobs (CI runs the tests as root)"
command -v sbatch >/dev/null || fail "sbatch not found: run scripts/setup.sh (it installs slurm-client, slurmctld, slurmd, munge)"

tmp=$(mktemp -d /tmp/grainreel-sweep-slurm.XXXXXX)
chmod 0755 "$tmp"  # munged, as the munge user, must reach the cluster's folder below
export GRAINREEL_SLURM_DIR=$tmp/cluster
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
port=18817
while ! { port_free "$port" && port_free $((port + 1)); }; do
  port=$((port + 2))
  [ "$port" -lt 19817 ] || fail "no free pair of ports in 18817-19816"
done
export GRAINREEL_SLURM_PORT=$port
finish() {
  local status=$?
  trap - EXIT
  "$cluster_script" stop || status=1
  if [ "$status" -eq 0 ]; then rm -rf "$tmp"; else echo "kept $tmp" >&2; fi
  exit "$status"
}
trap finish EXIT
eval "$("$cluster_script" start)"

# Each run is the pile's first 80 ms, about 1.5 s after a relaxation of about 1 s (shared).
sweep_args=("$scene" --grid material.wall.friction=0.5,2 --grid material.particle.restitution=0.9,0.96
            --seeds 1-2 --set run.duration=0.08 --quiet)

# Waits until no job of this cluster is queued or running (at most a minute and a half).
wait_jobs() {
  local k
  for k in $(seq 1 180); do
    [ -z "$(squeue -h -o %i)" ] && return 0
    sleep 0.5
  done
  squeue
  fail "jobs still queued after 90 s"
}

"$grainreel" sweep "${sweep_args[@]}" -o "$tmp/slurm" --slurm --array-max 2
# Cancel the first task seen running once its run has taken its folder (its lock), in its
# relaxation or after it: either way the run must take the SIGTERM, say "interrupted", and the
# resumed sweep must end as the local one (from its checkpoint if it had one, else afresh).
# The runs' names, by task id, read once: the loop must be quick to catch a run of about a second.
mapfile -t names < <(python3 -c "import json; [print(r['name']) for r in json.load(open('$tmp/slurm/sweep.json'))['runs']]")
cancelled=""
for k in $(seq 1 1200); do
  for task in $(squeue -h -t R -n grainreel-sweep -o %K 2>/dev/null || true); do
    case "$task" in *[!0-9]*|"") continue ;; esac
    name=${names[$task]}
    if [ -e "$tmp/slurm/runs/$name/.grainreel.lock" ]; then
      job=$(squeue -h -t R -n grainreel-sweep -o '%i %K' | awk -v t="$task" '$2 == t {print $1; exit}')
      scancel "$job"
      cancelled=$name
      break 2
    fi
  done
  sleep 0.02
done
[ -n "$cancelled" ] || fail "no task was seen running"
wait_jobs
# The two preparations (one a seed) were relaxed once each, by the relaxation array, before the runs.
relaxed=$(ls "$tmp/slurm/relaxed"/*.csv | wc -l)
[ "$relaxed" -eq 2 ] || fail "$relaxed shared relaxed states, not 2"
for run in "$tmp"/slurm/runs/*/; do
  [ "$run" = "$tmp/slurm/runs/$cancelled/" ] && continue
  grep -q relaxed_from "$run/summary.json" || fail "$run did not start from the shared relaxation"
done
status=$(python3 -c "import json; print(json.load(open('$tmp/slurm/runs/$cancelled/summary.json'))['status'])")
[ "$status" = interrupted ] || fail "the cancelled run $cancelled says status '$status', not interrupted"
had_checkpoint=no
ls "$tmp/slurm/runs/$cancelled"/checkpoint-*.ckpt >/dev/null 2>&1 && had_checkpoint=yes
echo "cancelled $cancelled (checkpoint: $had_checkpoint)"
"$grainreel" sweep --status "$tmp/slurm" || true

"$grainreel" sweep --resume "$tmp/slurm" --slurm
wait_jobs
"$grainreel" sweep --status "$tmp/slurm" || fail "the resumed sweep is not complete"
if [ "$had_checkpoint" = yes ]; then
  grep -q resumed_from "$tmp/slurm/runs/$cancelled/summary.json" || fail "$cancelled was not resumed from its checkpoint"
fi

"$grainreel" sweep "${sweep_args[@]}" -o "$tmp/local" --jobs 2
python3 "$same_table" "$tmp/slurm/sweep.csv" "$tmp/local/sweep.csv" 8
# The same sweep with three runs an array task (3 + 3 + 2): the same table.
"$grainreel" sweep "${sweep_args[@]}" -o "$tmp/bundled" --slurm --runs-per-task 3 >/dev/null
wait_jobs
grep -q 'runs=(0,1,2 3,4,5 6,7)' "$tmp/bundled/slurm/sweep.sbatch" || fail "the bundled array's script: $(cat "$tmp/bundled/slurm/sweep.sbatch")"
python3 "$same_table" "$tmp/bundled/sweep.csv" "$tmp/local/sweep.csv" 8

# grainreel tradeoff through the same cluster: its runs an array, its comparison the gather job;
# the table's errors equal the same study's run locally.
trade_args=("$scene" --vary run.tc=1e-8,1e-7 --seeds 1,2 --set run.duration=0.02)
"$grainreel" tradeoff "${trade_args[@]}" -o "$tmp/trade-slurm" --slurm >/dev/null
wait_jobs
[ -f "$tmp/trade-slurm/tradeoff.md" ] || fail "the tradeoff's gather job wrote no tradeoff.md: $(cat "$tmp/trade-slurm/slurm/gather.out")"
"$grainreel" tradeoff "${trade_args[@]}" -o "$tmp/trade-local" --jobs 2 >/dev/null 2>&1 || fail "the local tradeoff failed"
python3 "$same_table" "$tmp/trade-slurm/tradeoff.csv" "$tmp/trade-local/tradeoff.csv" 2 --also-ignore process_seconds,cpu_seconds,peak_mib,output_mib
echo "PASS"
