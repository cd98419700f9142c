#!/usr/bin/env bash
# A one-node Slurm cluster on localhost, for trying and testing job arrays without a real cluster.
#
#   scripts/slurm-local.sh start    bring munged, slurmctld and slurmd up with an empty queue and
#                                   wait until the node takes jobs; a no-op when already up
#   scripts/slurm-local.sh stop     cancel every job, stop the three daemons, leave no process behind
#   scripts/slurm-local.sh status   say whether the cluster is up; exit 0 when up, 3 when not
#
# start, and status when up, print the line every shell that uses the cluster needs (Slurm's
# commands find the cluster through it) on stdout, and nothing else there, so that this works:
#
#   eval "$(scripts/slurm-local.sh start)"    # export SLURM_CONF=/tmp/grainreel-slurm/slurm.conf
#
# Messages go to stderr. start exits 1, with the log to read, when a daemon does not come up.
#
# Environment:
#   GRAINREEL_SLURM_DIR   the folder holding all of the cluster's state: slurm.conf, munge key and
#                         socket, pid files, logs, spool (default /tmp/grainreel-slurm)
#   GRAINREEL_SLURM_PORT  slurmctld's TCP port; slurmd takes the next one (default 6817); read at
#                         start only, written into slurm.conf
#
# Needs root, since slurmd must be root to start jobs as their users, and the Debian packages
# slurmctld, slurmd, slurm-client and munge (scripts/setup.sh). A system munged, if any, is left
# alone: this cluster has its own key and socket. Jobs are tracked without cgroups
# (proctrack/linuxproc, task/none), so nothing outside the state folder is left behind, and there
# is no accounting: poll squeue or `scontrol show job`, not sacct.
set -euo pipefail

state=${GRAINREEL_SLURM_DIR:-/tmp/grainreel-slurm}
ctld_port=${GRAINREEL_SLURM_PORT:-6817}
conf=$state/slurm.conf
munge_dir=$state/munge
munge_socket=$munge_dir/munge.socket
munge_pid=$munge_dir/munged.pid
ctld_pid=$state/slurmctld.pid
slurmd_pid=$state/slurmd.pid

# Seconds to wait for the daemons to answer after start, and for jobs and daemons to end on stop.
# The daemons answer within 2-3 s on a 2-core machine; the rest is margin for a loaded machine.
start_timeout=30
stop_timeout=30
# Slurm's pause between SIGTERM and SIGKILL when it ends a job (its default is 30 s); short so
# that stop is quick, long enough for a job's trap to write what it needs.
kill_wait=5

log() { echo "slurm-local: $*" >&2; }
die() { log "$*"; exit 1; }

usage() {
  echo "usage: $0 start|stop|status" >&2
  echo "  state folder: \$GRAINREEL_SLURM_DIR (now $state)" >&2
  exit 2
}

export_line() { echo "export SLURM_CONF=$conf"; }

# The pid in a pid file, if that process is alive and is the named program. The name check keeps a
# stale file from pointing at an unrelated process that has reused the pid.
live_pid() {
  local file=$1 name=$2 pid
  [ -r "$file" ] || return 1
  pid=$(tr -dc '0-9' <"$file")
  [ -n "$pid" ] || return 1
  [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ] || return 1
  # A zombie (dead, not yet reaped) still has its name.
  [ "$(sed -n 's/^State:[[:space:]]*\([A-Z]\).*/\1/p' "/proc/$pid/status" 2>/dev/null)" != Z ] || return 1
  echo "$pid"
}

munged_up() { live_pid "$munge_pid" munged >/dev/null; }
ctld_up() { live_pid "$ctld_pid" slurmctld >/dev/null; }
slurmd_up() { live_pid "$slurmd_pid" slurmd >/dev/null; }

# Up means the three daemons run and slurmctld sees the node ready for jobs.
cluster_up() {
  munged_up && ctld_up && slurmd_up || return 1
  SLURM_CONF=$conf scontrol ping 2>/dev/null | grep -q 'is UP' || return 1
  case $(SLURM_CONF=$conf sinfo -h -n localhost -o %t 2>/dev/null) in
    idle* | mix* | alloc*) return 0 ;;
    *) return 1 ;;
  esac
}

require_tools() {
  [ "$EUID" -eq 0 ] || die "must run as root (slurmd starts jobs as their users)"
  local tool
  for tool in munged slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
    command -v "$tool" >/dev/null ||
      die "$tool not found: run scripts/setup.sh (apt-get install slurmctld slurmd slurm-client munge)"
  done
  id munge >/dev/null 2>&1 || die "no munge user: run scripts/setup.sh (apt-get install munge)"
}

# The state folder must be ours: slurm.conf and the key are read from it as root.
make_state_dir() {
  mkdir -p "$state"
  [ "$(stat -c %u "$state")" = 0 ] || die "$state is not owned by root; set GRAINREEL_SLURM_DIR"
  chmod 0755 "$state"
  mkdir -p "$state/log" "$state/ctld" "$state/spool"
  # munged refuses a key that is not 0400 and owned by its user, and a socket folder that others
  # may write; clients need to search that folder to reach the socket.
  mkdir -p "$munge_dir"
  chown munge:munge "$munge_dir"
  chmod 0755 "$munge_dir"
  if [ ! -s "$munge_dir/munge.key" ]; then
    head -c 1024 /dev/urandom >"$munge_dir/munge.key"
  fi
  chown munge:munge "$munge_dir/munge.key"
  chmod 0400 "$munge_dir/munge.key"
  runuser -u munge -- test -w "$munge_dir" ||
    die "the munge user cannot reach $munge_dir: every folder above $state must be searchable (chmod o+x)"
}

write_conf() {
  local hardware
  # slurmd drains a node that claims more than it finds, so describe the node as slurmd itself
  # finds it: "NodeName=vm CPUs=2 Boards=1 SocketsPerBoard=1 CoresPerSocket=2 ThreadsPerCore=1
  # RealMemory=24105" less its name.
  hardware=$(slurmd -C 2>/dev/null | sed -n 's/^NodeName=[^ ]* \(CPUs=.*RealMemory=[0-9]*\).*/\1/p')
  if [ -z "$hardware" ]; then
    hardware="CPUs=$(nproc) RealMemory=$(awk '/^MemTotal:/ {print int($2 / 1024)}' /proc/meminfo)"
  fi
  cat >"$conf.tmp" <<EOF
# Written by scripts/slurm-local.sh: a one-node cluster whose state lies under $state.
ClusterName=grainreel
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$((ctld_port + 1))
# Root runs both daemons: no slurm user to create, and slurmd must be root anyway.
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$ctld_pid
SlurmdPidFile=$slurmd_pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
# Jobs are followed through /proc, not cgroups, so nothing outlives the cluster outside this folder.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# No slurmdbd: nothing is accounted, and sacct has nothing to show.
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# A job takes whole cores, so as many one-core tasks run at once as the node has cores.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
# No mail is sent; slurmctld logs an error at start when its default mailer is missing.
MailProg=/bin/true
ReturnToService=2
# Between SIGTERM and SIGKILL when a job ends; Slurm's default is 30 s.
KillWait=$kill_wait
InactiveLimit=0
# Start a job as soon as it can run: Slurm's default waits up to 3 s to batch submissions, which
# adds 3 s to every step of a sweep (array tasks beyond the CPUs, then the dependent job).
SchedulerParameters=batch_sched_delay=0
# slurmd -N localhost registers under this name, whatever the machine's hostname.
NodeName=localhost NodeAddr=127.0.0.1 $hardware State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
  mv "$conf.tmp" "$conf"
}

# Waits until the named check passes or the time runs out.
wait_for() {
  local seconds=$1
  shift
  local deadline=$((SECONDS + seconds))
  until "$@"; do
    [ "$SECONDS" -lt "$deadline" ] || return 1
    sleep 0.5
  done
}

# Ends daemons, given as pairs of pid file and program name, together: SIGTERM, then SIGKILL for
# any that outlasts the timeout. All are signalled before any is waited for, so that their
# shutdowns overlap.
stop_daemons_named() {
  local pids=() files=() pid
  while [ $# -ge 2 ]; do
    files+=("$1")
    if pid=$(live_pid "$1" "$2"); then
      pids+=("$pid")
      kill -TERM "$pid" 2>/dev/null || true
    fi
    shift 2
  done
  for pid in "${pids[@]}"; do
    if ! wait_for "$stop_timeout" not_alive "$pid"; then
      log "$(cat "/proc/$pid/comm" 2>/dev/null) ($pid) ignored SIGTERM; killing it"
      kill -KILL "$pid" 2>/dev/null || true
      wait_for 5 not_alive "$pid" || die "process $pid is still running"
    fi
  done
  rm -f "${files[@]}"
}

# Gone, or a zombie: a daemon's parent may be slow to reap it, or never do (a container's PID 1).
not_alive() {
  kill -0 "$1" 2>/dev/null || return 0
  [ "$(sed -n 's/^State:[[:space:]]*\([A-Z]\).*/\1/p' "/proc/$1/status" 2>/dev/null)" = Z ]
}

# Every process below the given ones, found through the parent pids in /proc.
descendants() {
  local frontier=" $* " found="" stat pid ppid rest
  while [ -n "${frontier// /}" ]; do
    local next=" "
    for stat in /proc/[0-9]*/stat; do
      read -r pid _ rest 2>/dev/null <"$stat" || continue
      # The fields after the command name, which may hold spaces, start after its last ')'.
      rest=${rest##*) }
      read -r _ ppid _ <<<"$rest"
      case $frontier in *" $ppid "*) next+="$pid " ;; esac
    done
    found+=$next
    frontier=$next
  done
  # shellcheck disable=SC2086  # one pid per word, on one line
  echo $found
}

no_steps() { [ -z "$(step_pids)" ]; }

queue_empty() { [ -z "$(SLURM_CONF=$conf squeue -h -o %A 2>/dev/null)" ]; }

# slurmstepd processes of this cluster: slurmd hands each its log file and working folder, both
# under the state folder, which tells them from another cluster's steps. Every process's name is
# read with a builtin, which keeps the scan quick (a program per process took 3 s).
step_pids() {
  local dir comm fd
  for dir in /proc/[0-9]*; do
    read -r comm 2>/dev/null <"$dir/comm" || continue
    [ "$comm" = slurmstepd ] || continue
    for fd in "$dir/cwd" "$dir"/fd/*; do
      case $(readlink "$fd" 2>/dev/null) in
        "$state"/*) echo "${dir#/proc/}"; break ;;
      esac
    done
  done
}

# A failed start leaves nothing running.
start_failed() {
  log "$*"
  stop_daemons
  exit 1
}

start() {
  require_tools
  if cluster_up; then
    log "already up ($state)"
    export_line
    return 0
  fi
  # Whatever is left of an earlier, partial start goes first, so the daemons share one config.
  if munged_up || ctld_up || slurmd_up; then
    log "partly up; stopping what runs before starting again"
    stop_daemons
  fi
  make_state_dir
  write_conf
  export SLURM_CONF=$conf

  # Files of daemons that died without stop: each daemon writes its own at start, and munged
  # returns once its socket listens, so an old one would only hide a failed start.
  rm -f "$munge_pid" "$ctld_pid" "$slurmd_pid" "$munge_socket"
  runuser -u munge -- munged \
    --socket="$munge_socket" \
    --key-file="$munge_dir/munge.key" \
    --pid-file="$munge_pid" \
    --log-file="$munge_dir/munged.log" \
    --seed-file="$munge_dir/munged.seed" ||
    start_failed "munged did not start; see $munge_dir/munged.log"
  # -c: begin with an empty queue, not the jobs of an earlier run of this cluster.
  slurmctld -c || start_failed "slurmctld did not start; see $state/log/slurmctld.log"
  # -N: the node is named localhost in slurm.conf, whatever this machine's hostname.
  slurmd -c -N localhost || start_failed "slurmd did not start; see $state/log/slurmd.log"
  # The daemons fork before they bind their ports, so a daemon that fails (a port in use, say)
  # shows as a pid file whose process has gone.
  local deadline=$((SECONDS + start_timeout)) file
  until cluster_up; do
    for file in "$munge_pid:munged" "$ctld_pid:slurmctld" "$slurmd_pid:slurmd"; do
      if [ -e "${file%%:*}" ] && ! live_pid "${file%%:*}" "${file#*:}" >/dev/null; then
        start_failed "${file#*:} exited during start; see the logs in $state/log"
      fi
    done
    [ "$SECONDS" -lt "$deadline" ] ||
      start_failed "the cluster did not come up within ${start_timeout} s; see the logs in $state/log"
    sleep 0.5
  done
  log "up ($state)"
  export_line
}

stop_daemons() {
  local ids=() pids=()
  if ctld_up; then
    # slurmctld's shutdown leaves running jobs running, so cancel them and wait for the queue
    # to empty; Slurm sends SIGTERM, and SIGKILL after KillWait.
    mapfile -t ids < <(SLURM_CONF=$conf squeue -h -o %A 2>/dev/null || true)
    if [ ${#ids[@]} -gt 0 ]; then
      log "cancelling jobs: ${ids[*]}"
      SLURM_CONF=$conf scancel "${ids[@]}" 2>/dev/null || true
      # Without slurmd, running jobs cannot end; their processes are killed below.
      if slurmd_up; then
        wait_for "$stop_timeout" queue_empty || log "jobs still in the queue after ${stop_timeout} s"
      fi
    fi
  fi
  # A cancelled job leaves the queue before its processes have ended; slurmd ends them (SIGTERM,
  # then SIGKILL after KillWait) only while it runs.
  if slurmd_up && ! no_steps; then
    wait_for "$stop_timeout" no_steps || log "job steps still running after ${stop_timeout} s"
  fi
  stop_daemons_named "$slurmd_pid" slurmd "$ctld_pid" slurmctld
  # Steps that outlived their slurmd (it was killed, or jobs did not end in time), with the
  # jobs' processes below them.
  mapfile -t pids < <(step_pids)
  if [ ${#pids[@]} -gt 0 ]; then
    read -r -a pids <<<"$(descendants "${pids[@]}") ${pids[*]}"
    log "killing leftover job processes: ${pids[*]}"
    kill -KILL "${pids[@]}" 2>/dev/null || true
  fi
  # Last: slurmctld and slurmd authenticate through munged until they exit.
  stop_daemons_named "$munge_pid" munged
}

stop() {
  [ "$EUID" -eq 0 ] || die "must run as root"
  if [ ! -d "$state" ]; then
    log "down (no $state)"
    return 0
  fi
  stop_daemons
  log "down ($state)"
}

status() {
  if cluster_up; then
    log "up ($state)"
    export_line
    return 0
  fi
  local part=()
  munged_up && part+=(munged)
  ctld_up && part+=(slurmctld)
  slurmd_up && part+=(slurmd)
  if [ ${#part[@]} -gt 0 ]; then
    log "not ready ($state): running ${part[*]}"
  else
    log "down ($state)"
  fi
  return 3
}

[ $# -eq 1 ] || usage
case $1 in
  start) start ;;
  stop) stop ;;
  status) status ;;
  *) usage ;;
esac
