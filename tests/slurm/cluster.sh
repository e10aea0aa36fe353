#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, for tests/slurm.rs: Debian's slurm-wlm 22.05
# (slurmctld and slurmd on localhost, one partition of this machine's CPUs) with munge.
#   tests/slurm/cluster.sh start DIR   installs what is missing, starts munged (if not running),
#                                      slurmctld and slurmd; their config, state and logs in DIR
#                                      (use with SLURM_CONF=DIR/slurm.conf); waits for the node
#   tests/slurm/cluster.sh stop DIR    cancels DIR's jobs and stops its daemons (and munged, if
#                                      start started it)
# Needs root (or passwordless sudo): exits 77 without it. Idempotent: start on a running cluster
# restarts it.
set -euo pipefail
cmd="${1:-}"
dir="${2:-}"
if [ -z "$cmd" ] || [ -z "$dir" ]; then
  echo "usage: $0 start|stop DIR" >&2
  exit 2
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if sudo -n true 2>/dev/null; then SUDO="sudo -n"; else
    echo "cluster.sh: starting SLURM daemons needs root or passwordless sudo" >&2
    exit 77
  fi
fi
mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
conf="$dir/slurm.conf"
export SLURM_CONF="$conf"

stop() {
  if [ -f "$conf" ]; then scancel --full --quiet --user="$(id -un)" 2>/dev/null || true; fi
  for d in slurmd slurmctld; do
    if [ -f "$dir/$d.pid" ]; then
      pid="$(cat "$dir/$d.pid")"
      $SUDO kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      rm -f "$dir/$d.pid"
    fi
    # without its pid file (a folder removed under it), the daemon is found by its config
    $SUDO pkill -f "^$d -f $conf\$" 2>/dev/null || true
  done
}

if [ "$cmd" = "stop" ]; then
  stop
  # a munged this script started goes too; one that was running before stays
  if [ -f "$dir/munged.ours" ]; then
    $SUDO pkill -x munged 2>/dev/null || true
    rm -f "$dir/munged.ours"
  fi
  exit 0
fi
if [ "$cmd" != "start" ]; then
  echo "usage: $0 start|stop DIR" >&2
  exit 2
fi

# bsdextrautils: `column`, which the README's cluster example reads the merged CSV with
packages=(slurmctld slurmd slurm-client munge bsdextrautils)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "cluster.sh: installing ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# munge: the key the package made, its run and log folders owned by munge, the daemon as munge
if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
  $SUDO mkdir -p /run/munge /var/log/munge /var/lib/munge
  if [ ! -s /etc/munge/munge.key ]; then $SUDO mungekey --create --force 2>/dev/null || $SUDO create-munge-key -f; fi
  $SUDO chown -R munge:munge /run/munge /var/log/munge /var/lib/munge /etc/munge
  $SUDO chmod 0755 /run/munge
  $SUDO chmod 0700 /etc/munge
  $SUDO chmod 0400 /etc/munge/munge.key
  $SUDO pkill -x munged 2>/dev/null || true
  $SUDO su -s /bin/sh munge -c /usr/sbin/munged
  touch "$dir/munged.ours"
  for _ in $(seq 50); do munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n </dev/null | unmunge >/dev/null
fi

stop
rm -rf "$dir/state" "$dir/spool"
mkdir -p "$dir/state" "$dir/spool" "$dir/log"
node="$(hostname -s)"
cpus="$(nproc)"
mem="$(awk '/MemTotal/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)"
ctl_port="${TREAD_SLURMCTLD_PORT:-16817}"
d_port="${TREAD_SLURMD_PORT:-16818}"
cat > "$conf" <<CONF
# A single-node test cluster (tests/slurm/cluster.sh)
ClusterName=tread-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctl_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=600
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=tread Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
$SUDO env SLURM_CONF="$conf" slurmctld -f "$conf"
$SUDO env SLURM_CONF="$conf" slurmd -f "$conf"
for _ in $(seq 100); do
  state="$(sinfo -h -o %T 2>/dev/null || true)"
  if [ "$state" = "idle" ]; then
    echo "cluster.sh: node $node idle ($cpus CPUs), partition tread; SLURM_CONF=$conf" >&2
    exit 0
  fi
  sleep 0.2
done
echo "cluster.sh: the node did not come up (state: ${state:-none}); logs:" >&2
tail -n 20 "$dir/log/"*.log >&2 || true
exit 1
