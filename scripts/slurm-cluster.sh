#!/usr/bin/env bash
# A throw-away single-node Slurm cluster on this machine, for testing hv submit
# (docs/farm.md): munged, slurmctld and slurmd from Debian's slurm-wlm and munge, run as
# root without systemd or cgroups, everything (key, socket, config, state, logs) under
# one folder and on their own ports, so nothing of a real installation is touched.
#
#   scripts/slurm-cluster.sh up [DIR]     install the packages if missing, start it, wait for the node
#   scripts/slurm-cluster.sh down [DIR]   cancel its jobs and stop the daemons it started
#   scripts/slurm-cluster.sh conf [DIR]   print the slurm.conf path (client commands need SLURM_CONF=it)
#
# DIR defaults to /tmp/hv-slurm. scripts/test.sh runs "up" before the tests and "down"
# after them; tests/jobs/farm_test.cpp uses the cluster when SLURM_CONF is set.
set -euo pipefail

cmd=${1:-}
dir=${2:-/tmp/hv-slurm}
conf=$dir/slurm.conf
sock=$dir/munge/socket
port=${HV_SLURM_PORT:-16917}   # slurmctld; slurmd uses the next one
export SLURM_CONF=$conf

say() { echo "slurm-cluster: $*" >&2; }
running() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

install() {
  command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null &&
    command -v sbatch >/dev/null && return 0
  [ "$(id -u)" -eq 0 ] || { say "needs root to install slurm-wlm and munge"; return 1; }
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends slurm-wlm munge >/dev/null ||
    { apt-get -o DPkg::Lock::Timeout=600 update -q >/dev/null &&
      apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends slurm-wlm munge >/dev/null; }
}

configure() {
  mkdir -p "$dir"/{munge,state,spool,log,run}
  chmod 755 "$dir"   # munged refuses a socket under a folder others cannot enter (mktemp -d makes 700)
  chmod 700 "$dir/munge"
  mkdir -p "$(dirname "$sock")"
  # The node exactly as slurmd sees it, or it is drained as INVALID.
  local hw mem host
  hw=$(slurmd -C | head -1 | tr ' ' '\n' | grep -E '^(CPUs|Boards|SocketsPerBoard|CoresPerSocket|ThreadsPerCore)=' | tr '\n' ' ')
  mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)
  host=$(hostname -s)
  : > "$dir/plugstack.conf"
  cat > "$conf" <<EOF
# Written by hv's scripts/slurm-cluster.sh: a test cluster, one node, no cgroups.
ClusterName=hvtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
PlugStackConfig=$dir/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
MailProg=/bin/true
MinJobAge=300
KillWait=5
NodeName=hvnode NodeHostname=$host NodeAddr=127.0.0.1 ${hw}RealMemory=$mem State=UNKNOWN
PartitionName=hvtest Nodes=hvnode Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  if [ ! -s "$dir/munge/key" ]; then
    dd if=/dev/urandom of="$dir/munge/key" bs=1024 count=1 status=none
    chmod 400 "$dir/munge/key"
  fi
  chmod 755 "$(dirname "$sock")"
  if ! running "$dir/run/munged.mine"; then
    munged -F --key-file="$dir/munge/key" --socket="$sock" --pid-file="$dir/munge/pid" \
      --log-file="$dir/log/munged.log" --seed-file="$dir/munge/seed" </dev/null >>"$dir/log/munged.out" 2>&1 &
    echo $! > "$dir/run/munged.mine"
  fi
  local i
  for i in $(seq 100); do munge -S "$sock" -n 2>/dev/null | unmunge -S "$sock" >/dev/null 2>&1 && break; sleep 0.1; done
  if ! running "$dir/run/slurmctld.mine"; then
    slurmctld -D -i -f "$conf" </dev/null >>"$dir/log/slurmctld.out" 2>&1 &
    echo $! > "$dir/run/slurmctld.mine"
  fi
  for i in $(seq 150); do scontrol ping 2>/dev/null | grep -q 'is UP' && break; sleep 0.2; done
  scontrol ping 2>/dev/null | grep -q 'is UP' || { say "slurmctld did not come up:"; tail -20 "$dir/log/slurmctld.log" >&2; return 1; }
  if ! running "$dir/run/slurmd.mine"; then
    slurmd -D -N hvnode -f "$conf" </dev/null >>"$dir/log/slurmd.out" 2>&1 &
    echo $! > "$dir/run/slurmd.mine"
  fi
  local state=""
  for i in $(seq 150); do
    state=$(sinfo -h -n hvnode -o '%T' 2>/dev/null || true)
    case "$state" in idle*|mixed*|allocated*) say "up: node hvnode is $state; SLURM_CONF=$conf"; return 0 ;; esac
    sleep 0.2
  done
  say "node state '$state':"; tail -20 "$dir/log/slurmd.log" >&2
  return 1
}

stop() {
  if running "$dir/run/slurmctld.mine"; then scancel --quiet --partition=hvtest 2>/dev/null || true; fi
  local f pid
  for f in slurmd slurmctld munged; do  # the daemons this script started, in this order
    running "$dir/run/$f.mine" || { rm -f "$dir/run/$f.mine"; continue; }
    pid=$(cat "$dir/run/$f.mine")
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    rm -f "$dir/run/$f.mine"
  done
}

case "$cmd" in
  up) install && configure && start ;;
  down) stop ;;
  conf) echo "$conf" ;;
  *) sed -n '2,12p' "$0" >&2; exit 2 ;;
esac
