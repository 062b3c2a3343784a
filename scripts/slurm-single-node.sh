#!/usr/bin/env bash
# A one-machine Slurm cluster for trying `cosil sweep --slurm` and for its CI test (tests/apps/test_slurm.sh):
# munged, slurmctld and slurmd from Debian 12's packages, started in the foreground of background jobs and
# tracked by their process ids — no systemd, no init scripts, nothing written outside the cluster's folder.
#
#   scripts/slurm-single-node.sh up       install the packages if missing (root), write the configuration, start
#                                         the daemons and wait until the node takes jobs
#   scripts/slurm-single-node.sh down     cancel the jobs, wait for them to end, stop the daemons
#   scripts/slurm-single-node.sh status   the daemons, sinfo and squeue
#   scripts/slurm-single-node.sh wait ID  wait until job ID (an array too) has left the queue
#
# Clients need the configuration's path: `. "$COSIL_SLURM_DIR/env"` exports SLURM_CONF after `up`.
# Settings (environment): COSIL_SLURM_DIR (default /tmp/cosil-slurm; emptied by `up`), COSIL_SLURM_CPUS (default
# nproc), COSIL_SLURM_PORT (slurmctld's port, default 6817; slurmd takes the next one).
#
# Why each setting of the configuration is there (each was needed on Debian 12, Slurm 22.05, munge 0.5.15):
#   SlurmUser=root              the state folders are root's; slurmctld as user slurm refuses them
#   AuthInfo=socket=…           our own munge socket (no /run/munge without systemd); clients read it from here
#   SelectTypeParameters=CR_Core  cores are the resource; with memory too and no DefMemPerCPU every job would
#                               take the whole node and an array would run one task at a time
#   batch_sched_delay=0         the default (3 s) starts array tasks one wave every 3 s
#   MinJobAge=86400             finished job records stay (the default 300 s drops them during a long sweep)
#   MaxArraySize                Slurm's default (1001) unless COSIL_SLURM_MAX_ARRAY_SIZE sets it: the test
#                               checks packing against a small one
#   MailProg=/bin/true          the default /bin/mail is not installed
#   task/none + linuxproc       no cgroups here: CPUs per task are not enforced, so cosil sweep sets the
#                               threads itself (--threads-per-run) and does not pin inside a task
set -euo pipefail

dir=${COSIL_SLURM_DIR:-/tmp/cosil-slurm}
cpus=${COSIL_SLURM_CPUS:-$(nproc)}
port=${COSIL_SLURM_PORT:-6817}
max_array=${COSIL_SLURM_MAX_ARRAY_SIZE:-1001}
packages=(slurmctld slurmd slurm-client munge)
daemons=(munged slurmctld slurmd)

say() { echo "slurm-single-node: $*" >&2; }
die() { say "$*"; exit 1; }
pid_of() { cat "$dir/run/$1.pid.bg" 2>/dev/null || true; }
running() { local p; p=$(pid_of "$1"); [ -n "$p" ] && kill -0 "$p" 2>/dev/null; }

install_packages() {
  local missing=() p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ "${#missing[@]}" -eq 0 ] && return 0
  [ "$(id -u)" = 0 ] || die "needs root to install ${missing[*]}"
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  # the package scripts try to start the services: refused where policy-rc.d says so (harmless)
  apt-get -o DPkg::Lock::Timeout=600 update -qq >/dev/null || true
  apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

write_configuration() {
  mkdir -p "$dir"/{etc,run,state,log,spool/ctld,spool/d}
  touch "$dir/.cosil-slurm"
  chmod 755 "$dir" "$dir/run" "$dir/etc"  # munged wants its socket's folder searchable by all
  chmod 700 "$dir/state"                   # and its seed's folder private
  cat > "$dir/etc/slurm.conf" <<EOF
# written by cosil's scripts/slurm-single-node.sh: one node, $cpus CPUs
ClusterName=cosil-single
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/run/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
StateSaveLocation=$dir/spool/ctld
SlurmdSpoolDir=$dir/spool/d
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
MinJobAge=86400
MaxJobCount=100000
MaxArraySize=$max_array
MailProg=/bin/true
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
  echo "export SLURM_CONF=$dir/etc/slurm.conf" > "$dir/env"
}

start() {  # start NAME COMMAND...: in the background, its pid recorded
  local name=$1; shift
  "$@" > "$dir/log/$name.out" 2>&1 &
  echo $! > "$dir/run/$name.pid.bg"
}

up() {
  [ "$(id -u)" = 0 ] || die "slurmd must run as root"
  case "$dir" in /?*/?*) ;; *) die "COSIL_SLURM_DIR must be an absolute path two levels deep at least, not '$dir'" ;; esac
  if [ -d "$dir" ]; then
    for d in "${daemons[@]}"; do running "$d" && die "$d of an earlier 'up' still runs (pid $(pid_of "$d")); run '$0 down' first"; done
    [ -z "$(ls -A "$dir")" ] || [ -e "$dir/.cosil-slurm" ] || die "$dir holds files this script did not write; not emptying it"
  fi
  install_packages
  for p in "$port" "$((port + 1))"; do
    (exec 3<> "/dev/tcp/127.0.0.1/$p") 2> /dev/null && die "TCP port $p is in use (another Slurm?); set COSIL_SLURM_PORT"
  done
  rm -rf "$dir"
  write_configuration
  export SLURM_CONF=$dir/etc/slurm.conf
  mungekey --create --keyfile="$dir/etc/munge.key"
  start munged munged --foreground --key-file="$dir/etc/munge.key" --socket="$dir/run/munge.socket" \
    --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/state/munged.seed"
  for _ in $(seq 50); do [ -S "$dir/run/munge.socket" ] && break; sleep 0.1; done
  munge -S "$dir/run/munge.socket" -n < /dev/null | unmunge -S "$dir/run/munge.socket" > /dev/null \
    || die "munged does not answer: $(cat "$dir/log/munged.out")"
  start slurmctld slurmctld -D -f "$SLURM_CONF"
  start slurmd slurmd -D -N localhost -f "$SLURM_CONF"
  local state=""
  for _ in $(seq 300); do
    state=$(sinfo -h -n localhost -o %T 2> /dev/null || true)
    [ "$state" = idle ] && break
    for d in slurmctld slurmd; do running "$d" || die "$d exited: $(tail -5 "$dir/log/$d.out")"; done
    sleep 0.2
  done
  [ "$state" = idle ] || die "the node is '$state', not idle, after 60 s (logs in $dir/log)"
  say "up: node localhost idle with $cpus CPUs; clients: . $dir/env"
}

down() {
  export SLURM_CONF=$dir/etc/slurm.conf
  if running slurmctld; then
    # jobs first: a slurmstepd whose slurmd is gone ignores SIGTERM and stays
    local jobs
    jobs=$(squeue -h -o %F 2> /dev/null | sort -u | tr '\n' ' ')
    [ -z "${jobs// /}" ] || { say "cancelling $jobs"; scancel $jobs 2> /dev/null || true; }
    for _ in $(seq 150); do [ -z "$(squeue -h 2> /dev/null)" ] && break; sleep 0.2; done
  fi
  for d in slurmd slurmctld munged; do running "$d" && kill -TERM "$(pid_of "$d")"; done
  for _ in $(seq 50); do
    local left=0
    for d in "${daemons[@]}"; do running "$d" && left=1; done
    [ "$left" = 0 ] && break
    sleep 0.2
  done
  for d in "${daemons[@]}"; do running "$d" && { say "$d ignores SIGTERM: SIGKILL"; kill -KILL "$(pid_of "$d")"; }; done
  # any job step of ours still there (its environment names our configuration)
  local f p
  for f in /proc/[0-9]*/environ; do
    p=${f#/proc/}; p=${p%/environ}
    [ "$(cat "/proc/$p/comm" 2> /dev/null)" = slurmstepd ] || continue
    tr '\0' '\n' < "$f" 2> /dev/null | grep -qx "SLURM_CONF=$dir/etc/slurm.conf" && kill -KILL "$p" 2> /dev/null || true
  done
  say "down"
}

status() {
  for d in "${daemons[@]}"; do
    if running "$d"; then echo "$d: pid $(pid_of "$d")"; else echo "$d: not running"; fi
  done
  if running slurmctld; then export SLURM_CONF=$dir/etc/slurm.conf; sinfo; squeue; fi
}

wait_for() {  # polls every second (sbatch --wait backs off to 32 s between polls)
  export SLURM_CONF=$dir/etc/slurm.conf
  while [ -n "$(squeue -h -j "$1" 2> /dev/null)" ]; do sleep 1; done
}

case "${1:-}" in
  up) up ;;
  down) down ;;
  status) status ;;
  wait) [ -n "${2:-}" ] || die "usage: $0 wait JOBID"; wait_for "$2" ;;
  *) echo "usage: $0 up|down|status|wait JOBID" >&2; exit 2 ;;
esac
