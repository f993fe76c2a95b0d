#!/usr/bin/env bash
# A one-node Slurm cluster on 127.0.0.1 for tests and for trying `iif sweep --slurm` on a laptop.
#
#   eval "$(scripts/slurm-local.sh start)"   # prints `export SLURM_CONF=...` lines on stdout
#   sbatch --array=0-3%2 --wait job.sh
#   scripts/slurm-local.sh status            # scontrol ping + sinfo of that cluster
#   scripts/slurm-local.sh stop              # stops the daemons by pid, removes the folder
#
# Everything lives in one temporary folder (IIF_SLURM_DIR, printed by start): a generated
# slurm.conf, a fresh munge key, state/spool/log folders, and the pid of every daemon this script
# started. Nothing under /etc or /run is touched, so it runs beside a system Slurm or munge and
# two clusters can run at once (ports are chosen free). Daemons run as the calling user
# (SlurmUser = that user; CI runs as root), with proctrack/linuxproc and task/none so that no
# cgroup setup is needed. Needs Debian's slurm-wlm and munge (scripts/install-deps.sh).
#
# start [DIR]     DIR: where to put the cluster (default: a new mktemp -d folder)
#                 IIF_SLURM_START_TIMEOUT: seconds to wait for the node to be idle (default 60)
# stop [DIR]      DIR default: $IIF_SLURM_DIR, else the folder of $SLURM_CONF when start made it
# status [DIR]
set -euo pipefail

die() { echo "slurm-local: $*" >&2; exit 1; }
log() { echo "slurm-local: $*" >&2; }

need() {
  local missing=()
  for b in "$@"; do command -v "$b" >/dev/null 2>&1 || [ -x "/usr/sbin/$b" ] || missing+=("$b"); done
  [ ${#missing[@]} -eq 0 ] || die "missing ${missing[*]} (Debian: apt-get install slurm-wlm munge; or scripts/install-deps.sh)"
}
bin() { command -v "$1" 2>/dev/null || echo "/usr/sbin/$1"; }

# The folder of a cluster this script started: an argument, IIF_SLURM_DIR, or SLURM_CONF's folder.
cluster_dir() {
  local d="${1:-${IIF_SLURM_DIR:-}}"
  if [ -z "$d" ] && [ -n "${SLURM_CONF:-}" ]; then d="$(dirname "$SLURM_CONF")"; fi
  [ -n "$d" ] || die "which cluster? pass its folder or set IIF_SLURM_DIR (printed by start)"
  [ -f "$d/.iif-slurm-local" ] || die "$d is not a cluster made by slurm-local.sh start"
  echo "$d"
}

# N free TCP ports on 127.0.0.1 (bound to port 0, so the kernel picks them, then released).
free_ports() {
  python3 - "$1" <<'EOF'
import socket, sys
socks = [socket.socket() for _ in range(int(sys.argv[1]))]
for s in socks: s.bind(("127.0.0.1", 0))
print(" ".join(str(s.getsockname()[1]) for s in socks))
EOF
}

pid_alive() { [ -n "$1" ] && kill -0 "$1" 2>/dev/null; }

# Stops the daemons recorded under DIR/pids, newest first (slurmd, slurmctld, munged): TERM, then
# KILL after 10 s. Only these pids are signalled.
stop_daemons() {
  local dir="$1" name pid
  for name in slurmd slurmctld munged; do
    [ -f "$dir/pids/$name" ] || continue
    pid="$(cat "$dir/pids/$name")"
    if pid_alive "$pid"; then
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 100); do pid_alive "$pid" || break; sleep 0.1; done
      if pid_alive "$pid"; then
        log "$name (pid $pid) did not stop in 10 s; killing it"
        kill -KILL "$pid" 2>/dev/null || true
      fi
    fi
    rm -f "$dir/pids/$name"
  done
}

# Starts a daemon in the foreground of a background job, with no terminal or pipe of ours held
# open (a test runner waiting on our stdout would otherwise hang), and records its pid.
spawn() {
  local dir="$1" name="$2"
  shift 2
  "$@" </dev/null >>"$dir/log/$name.out" 2>&1 &
  echo $! >"$dir/pids/$name"
}

cmd_start() {
  need slurmctld slurmd slurmstepd munged sbatch scontrol sinfo python3
  local dir="${1:-}"
  if [ -z "$dir" ]; then dir="$(mktemp -d "${TMPDIR:-/tmp}/iif-slurm.XXXXXX")"; else mkdir -p "$dir"; fi
  dir="$(cd "$dir" && pwd)"
  [ ! -f "$dir/.iif-slurm-local" ] || ! pid_alive "$(cat "$dir/pids/slurmctld" 2>/dev/null || true)" ||
    die "a cluster already runs in $dir (stop it first)"
  touch "$dir/.iif-slurm-local"
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log" "$dir/pids"
  chmod 700 "$dir/munge"
  # On any failure from here on, stop what was started and show the logs.
  trap 'rc=$?; if [ $rc -ne 0 ]; then log "start failed; logs in $dir/log:"; tail -n 20 "$dir"/log/* >&2 || true; stop_daemons "$dir"; fi' EXIT

  local user; user="$(id -un)"
  local ports; read -r -a ports <<<"$(free_ports 2)"
  # The node as slurmd sees it (CPUs, sockets, cores, memory), renamed; a configured node bigger
  # than the machine would be drained as "Low RealMemory" / "Low socket*core*thread count".
  local node_line; node_line="$("$(bin slurmd)" -C | head -n 1 | sed -E 's/^NodeName=[^ ]+ //')"

  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$dir/munge/munge.key"
  # --force: munged refuses a key or socket folder under a world-writable /tmp without it.
  spawn "$dir" munged "$(bin munged)" --foreground --force --key-file="$dir/munge/munge.key" \
    --socket="$dir/munge/munge.socket" --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/munged.seed" \
    --log-file="$dir/log/munged.log"
  for _ in $(seq 50); do [ -S "$dir/munge/munge.socket" ] && break; sleep 0.1; done
  [ -S "$dir/munge/munge.socket" ] || die "munged did not create its socket"

  cat >"$dir/slurm.conf" <<EOF
# Generated by scripts/slurm-local.sh: a one-node cluster on 127.0.0.1.
ClusterName=iif-local
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=${ports[0]}
SlurmdPort=${ports[1]}
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/%n
SlurmctldPidFile=$dir/state/slurmctld.pid
SlurmdPidFile=$dir/spool/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MailProg=/bin/true
# Fast turnaround for tests: poll the queue often, forget finished jobs after a minute.
SchedulerParameters=sched_interval=1
MinJobAge=60
KillWait=5
NodeName=iif-local NodeHostname=$(hostname -s) NodeAddr=127.0.0.1 $node_line State=UNKNOWN
PartitionName=debug Nodes=iif-local Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$dir/slurm.conf"
  spawn "$dir" slurmctld "$(bin slurmctld)" -D -i -f "$SLURM_CONF"
  spawn "$dir" slurmd "$(bin slurmd)" -D -N iif-local -f "$SLURM_CONF"

  local timeout="${IIF_SLURM_START_TIMEOUT:-60}" t0=$SECONDS state=""
  while :; do
    for name in munged slurmctld slurmd; do
      pid_alive "$(cat "$dir/pids/$name")" || die "$name exited (see $dir/log/$name.log and $name.out)"
    done
    state="$(sinfo -h -N -n iif-local -o '%T' 2>/dev/null || true)"
    [ "$state" = "idle" ] && break
    [ $((SECONDS - t0)) -lt "$timeout" ] || die "node not idle after ${timeout} s (state: '${state:-no answer}')"
    sleep 0.5
  done
  trap - EXIT
  log "one-node cluster up in $((SECONDS - t0)) s ($dir)"
  echo "export SLURM_CONF=$dir/slurm.conf"
  echo "export IIF_SLURM_DIR=$dir"
}

cmd_stop() {
  local dir; dir="$(cluster_dir "${1:-}")"
  stop_daemons "$dir"
  rm -rf "$dir"
  log "stopped ($dir removed)"
}

cmd_status() {
  local dir; dir="$(cluster_dir "${1:-}")"
  export SLURM_CONF="$dir/slurm.conf"
  local name pid
  for name in munged slurmctld slurmd; do
    pid="$(cat "$dir/pids/$name" 2>/dev/null || true)"
    if pid_alive "$pid"; then echo "$name: running (pid $pid)"; else echo "$name: not running"; fi
  done
  scontrol ping || true
  sinfo -N -l || true
}

case "${1:-}" in
  start) shift; cmd_start "$@" ;;
  stop) shift; cmd_stop "$@" ;;
  status) shift; cmd_status "$@" ;;
  *) echo "usage: scripts/slurm-local.sh start [DIR] | stop [DIR] | status [DIR]" >&2; exit 2 ;;
esac
