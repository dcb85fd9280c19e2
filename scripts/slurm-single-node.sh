#!/usr/bin/env bash
# Start a single-node Slurm (controller and compute node on localhost) from Debian's
# packages and run a suite through `sbatch --array` with the script that
# `rlsuite plan --emit slurm` writes; then compare with a single-machine run.
#
#   sudo scripts/slurm-single-node.sh [SUITE] [SHARDS]    (default: suites/quick.yaml 4)
#
# Run as root on a Debian machine (a throwaway one: it installs slurm-wlm and munge and
# writes /etc/slurm/slurm.conf). Leaves slurmctld, slurmd and munged running; stop them
# with `kill "$(cat FILE)"` for the pid files /run/slurm-single-node/slurmctld.pid,
# /run/slurm-single-node/slurmd.pid and /run/munge/munged.pid.
# Tried on this project's Debian 12 container (slurm-wlm 22.05, munge 0.5.15): the 4
# shards of suites/quick.yaml ran as a job array, the dependent merge job wrote the
# report, and it matched a single-machine run byte for byte.
set -euo pipefail
cd "$(dirname "$0")/.."
SUITE=${1:-suites/quick.yaml}
SHARDS=${2:-4}
RUN=/run/slurm-single-node
mkdir -p "$RUN"

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get install -y slurm-wlm munge >/dev/null 2>&1 \
    || { apt-get update >/dev/null && apt-get install -y slurm-wlm munge >/dev/null; }
fi

# munge: a key and the daemon.
if [ ! -s /etc/munge/munge.key ]; then
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
if ! munge -n >/dev/null 2>&1; then
  runuser -u munge -- munged --force
  sleep 1
fi
munge -n | unmunge >/dev/null

# Slurm: one node, this machine, without cgroups (containers rarely allow them).
HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
chown slurm:slurm /var/spool/slurmctld /var/log/slurm 2>/dev/null || true
cat > /etc/slurm/slurm.conf <<EOF
ClusterName=single
SlurmctldHost=$HOST
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
MaxArraySize=1001
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
[ -f "$RUN/slurmctld.pid" ] && kill -0 "$(cat "$RUN/slurmctld.pid")" 2>/dev/null || slurmctld
[ -f "$RUN/slurmd.pid" ] && kill -0 "$(cat "$RUN/slurmd.pid")" 2>/dev/null || slurmd
for _ in $(seq 30); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
  scontrol update nodename="$HOST" state=resume >/dev/null 2>&1 || true
  sleep 1
done
sinfo

# The suite through a job array, then the same on this machine alone.
cargo build --quiet
export RLSUITE="$PWD/target/debug/rlsuite"
WORK=$(mktemp -d /tmp/rlsuite-slurm.XXXXXX)
SUITE=$(realpath "$SUITE")
cd "$WORK"   # the jobs' logs/ go here
"$RLSUITE" plan "$SUITE" --emit slurm --shards "$SHARDS" --cache "$WORK/cache" --out "$WORK/merged" > "$WORK/submit.sh"
bash "$WORK/submit.sh"
for _ in $(seq 600); do
  [ -z "$(squeue -h -o %i)" ] && break
  sleep 1
done
"$RLSUITE" status "$SUITE" --cache "$WORK/cache"
"$RLSUITE" run "$SUITE" --out "$WORK/single" --quiet
for f in results.json curves.csv report.md report.html; do
  cmp "$WORK/merged/$f" "$WORK/single/$f"
done
echo "slurm: $SHARDS shards through sbatch --array merged byte-identically ($WORK)"
