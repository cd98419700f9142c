#!/usr/bin/env bash
# A real Slurm on localhost (scripts/slurm-local.sh) runs what parameter sweeps rely on: a job
# array writes one file per task, a job that depends on the array (afterany) gathers them, and a
# cancelled task gets SIGTERM in time to write a marker. The cluster is stopped afterwards, also
# on failure, and no daemon or job process of it may survive.
#
# usage: local_cluster_test.sh path/to/slurm-local.sh
# Needs root and the packages of scripts/setup.sh; fails, naming the fix, without them.
set -euo pipefail

cluster_script=${1:?usage: $0 path/to/slurm-local.sh}

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

[ "$EUID" -eq 0 ] || fail "must run as root: slurmd starts the jobs (CI runs the tests as root)"
command -v sbatch >/dev/null || fail "sbatch not found: run scripts/setup.sh (it installs slurm-client, slurmctld, slurmd, munge)"

# Time limits in seconds. Jobs here start within a second or two and each takes well under one;
# the margins are for a loaded machine and keep the whole test far below its ctest TIMEOUT.
jobs_timeout=30
signal_timeout=15

# The test's own folder, and its own ports, so that a cluster a developer keeps running under the
# default folder and ports is neither reused nor disturbed.
tmp=$(mktemp -d /tmp/grainreel-slurm-test.XXXXXX)
# munged runs as the munge user, which must reach its folder below this one.
chmod 0755 "$tmp"
export GRAINREEL_SLURM_DIR=$tmp/cluster
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
port=16817
while ! { port_free "$port" && port_free $((port + 1)); }; do
  port=$((port + 2))
  [ "$port" -lt 17817 ] || fail "no free pair of ports in 16817-17816"
done
export GRAINREEL_SLURM_PORT=$port
work=$tmp/work
mkdir -p "$work/out" "$work/log"

daemon_pids=()

# Alive and not a zombie: a dead daemon stays a zombie until its parent, possibly a slow PID 1,
# reaps it.
running() {
  kill -0 "$1" 2>/dev/null || return 1
  [ "$(sed -n 's/^State:[[:space:]]*\([A-Z]\).*/\1/p' "/proc/$1/status" 2>/dev/null)" != Z ]
}

# Stops the cluster whatever happened; on failure shows the daemons' logs and keeps the folder.
finish() {
  local status=$?
  trap - EXIT
  if ! "$cluster_script" stop; then
    echo "FAIL: slurm-local.sh stop failed" >&2
    status=1
  fi
  local pid
  for pid in "${daemon_pids[@]}"; do
    if running "$pid"; then
      echo "FAIL: daemon $pid ($(cat "/proc/$pid/comm" 2>/dev/null)) still runs after stop" >&2
      status=1
    fi
  done
  if "$cluster_script" status >/dev/null 2>&1; then
    echo "FAIL: status says up after stop" >&2
    status=1
  fi
  if [ "$status" -ne 0 ]; then
    local f
    for f in "$GRAINREEL_SLURM_DIR"/log/*.log "$GRAINREEL_SLURM_DIR"/munge/munged.log "$work"/log/*; do
      [ -s "$f" ] || continue
      echo "--- $f (last 20 lines)" >&2
      tail -n 20 "$f" >&2
    done
    echo "kept for inspection: $tmp" >&2
  else
    rm -rf "$tmp"
    echo "PASS"
  fi
  exit "$status"
}
trap finish EXIT

# Polls until the command succeeds or the time runs out.
wait_for() {
  local seconds=$1
  shift
  local deadline=$((SECONDS + seconds))
  until "$@"; do
    [ "$SECONDS" -lt "$deadline" ] || return 1
    sleep 0.25
  done
}

# The states of a job (one line per array task), e.g. "COMPLETED COMPLETED COMPLETED".
job_states() {
  scontrol show job -o "$1" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | tr '\n' ' ' | sed 's/ $//'
}

# None of the jobs is pending, running or completing any more.
jobs_done() { [ -z "$(squeue -h -j "$1" -t PD,R,CG,CF,S 2>/dev/null)" ]; }

exports=$("$cluster_script" start) || fail "slurm-local.sh start failed"
eval "$exports"
[ -n "${SLURM_CONF:-}" ] || fail "slurm-local.sh start printed no SLURM_CONF"
for f in "$GRAINREEL_SLURM_DIR/munge/munged.pid" "$GRAINREEL_SLURM_DIR/slurmctld.pid" "$GRAINREEL_SLURM_DIR/slurmd.pid"; do
  daemon_pids+=("$(cat "$f")")
done

# start again is a no-op that prints the same line.
again=$("$cluster_script" start 2>/dev/null)
[ "$again" = "export SLURM_CONF=$SLURM_CONF" ] || fail "second start printed '$again'"
"$cluster_script" status >/dev/null 2>&1 || fail "status does not say up"

# An array of three tasks, each writing its own file, and a job gathering them after the array.
cat >"$work/task.sh" <<EOF
#!/bin/bash
echo "task \$SLURM_ARRAY_TASK_ID of \$SLURM_ARRAY_TASK_COUNT" >"$work/out/task_\$SLURM_ARRAY_TASK_ID.txt"
EOF
cat >"$work/gather.sh" <<EOF
#!/bin/bash
set -e
cat "$work"/out/task_0.txt "$work"/out/task_1.txt "$work"/out/task_2.txt >"$work/gathered.txt"
EOF
array_id=$(sbatch --parsable --job-name=grainreel-array --array=0-2 \
  --output="$work/log/array_%A_%a.out" "$work/task.sh")
gather_id=$(sbatch --parsable --job-name=grainreel-gather --dependency="afterany:$array_id" \
  --output="$work/log/gather_%j.out" "$work/gather.sh")
echo "array job $array_id, gathering job $gather_id"

wait_for "$jobs_timeout" jobs_done "$array_id,$gather_id" ||
  fail "jobs not done after ${jobs_timeout} s: $(squeue -h -j "$array_id,$gather_id")"
states=$(job_states "$array_id")
[ "$states" = "COMPLETED COMPLETED COMPLETED" ] || fail "array tasks ended as '$states'"
states=$(job_states "$gather_id")
[ "$states" = COMPLETED ] || fail "gathering job ended as '$states'"
expected=$'task 0 of 3\ntask 1 of 3\ntask 2 of 3'
[ -f "$work/gathered.txt" ] || fail "the gathering job wrote no $work/gathered.txt"
gathered=$(cat "$work/gathered.txt")
[ "$gathered" = "$expected" ] || fail "gathered '$gathered', expected '$expected'"

# A long task, cancelled: Slurm sends SIGTERM first, which the trap records. The sleep runs in the
# background so that bash runs the trap at once instead of after the sleep.
cat >"$work/long.sh" <<EOF
#!/bin/bash
trap 'echo SIGTERM >"$work/out/long.signal"; exit 143' TERM
sleep 300 &
echo \$! >"$work/out/long.sleep-pid"
wait \$!
EOF
long_id=$(sbatch --parsable --job-name=grainreel-long --array=0 \
  --output="$work/log/long_%A_%a.out" "$work/long.sh")
wait_for "$jobs_timeout" test -s "$work/out/long.sleep-pid" ||
  fail "the long task did not start within ${jobs_timeout} s: $(squeue -h -j "$long_id")"
scancel "$long_id"
wait_for "$signal_timeout" test -s "$work/out/long.signal" ||
  fail "the cancelled task wrote no SIGTERM marker within ${signal_timeout} s"
[ "$(cat "$work/out/long.signal")" = SIGTERM ] || fail "marker says '$(cat "$work/out/long.signal")'"
wait_for "$signal_timeout" jobs_done "$long_id" || fail "the cancelled task is still in the queue"
states=$(job_states "$long_id")
[ "$states" = CANCELLED ] || fail "the cancelled task ended as '$states'"
sleep_pid=$(cat "$work/out/long.sleep-pid")
wait_for "$signal_timeout" eval "! running $sleep_pid" ||
  fail "the cancelled task's child $sleep_pid still runs"
