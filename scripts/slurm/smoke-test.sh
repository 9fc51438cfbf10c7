#!/usr/bin/env bash
# Single-node Slurm smoke test: run an experiment as a real Slurm job array of N shards and a
# dependent merge, and check the merged result.json is byte-identical to the unsharded run's.
#   [SCALE=full] scripts/slurm/smoke-test.sh [SPEC] [N] [EXPECTED_RESULT_JSON]
# Defaults: experiments/chi2-false-alarm.toml at quick scale, 4 shards, compared with the
# committed reports/chi2-false-alarm/result.json (the unsharded run's bytes, which CI's report
# step re-derives). Given SPEC without EXPECTED, it runs the unsharded experiment to compare.
#
# Where no cluster answers `sinfo`, it installs Debian's slurm-wlm and munge (root only), starts
# munged, slurmctld and slurmd itself (no systemd), and on exit stops exactly the daemons it
# started. Where it can neither find nor install Slurm, it says so and exits 0 (skipped).
# Facts behind the steps: ../shared/notes/slurm-single-node.md of the project's workspace.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
spec=${1:-experiments/chi2-false-alarm.toml}
n=${2:-4}
expected=${3:-}
if [[ -z $expected && $# -lt 1 ]]; then expected=reports/chi2-false-alarm/result.json; fi
scale=${SCALE:-quick}
work=${SMOKE_DIR:-$root/target/slurm-smoke}
bin=${MCVERIFY:-$root/target/x86_64-unknown-linux-gnu/release/mcverify}
[[ -x $bin ]] || { echo "slurm smoke test: build the binary first (cargo build --release): no $bin" >&2; exit 2; }
skip() { echo "slurm smoke test: SKIPPED: $*"; exit 0; }

started=()   # pidfiles of the daemons this script started, stopped in reverse order on exit
stop_started() {
  local i pid
  for ((i = ${#started[@]} - 1; i >= 0; i--)); do
    pid=$(cat "${started[i]}" 2>/dev/null || true)
    [[ -n $pid ]] && kill "$pid" 2>/dev/null || true
  done
  for ((i = ${#started[@]} - 1; i >= 0; i--)); do
    pid=$(cat "${started[i]}" 2>/dev/null || true)
    for _ in $(seq 50); do [[ -n $pid ]] && kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  done
}
trap stop_started EXIT

cluster_up() { sinfo -h -o %t 2>/dev/null | grep -q .; }

install_slurm() {
  command -v sbatch >/dev/null && command -v slurmctld >/dev/null && command -v munged >/dev/null && return 0
  [[ $(id -u) == 0 ]] || skip "Slurm is not installed and this is not root (cannot apt-get install slurm-wlm munge)"
  command -v apt-get >/dev/null || skip "Slurm is not installed and there is no apt-get"
  echo "slurm smoke test: installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q slurm-wlm munge >/dev/null 2>&1 \
    || { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q slurm-wlm munge >/dev/null 2>&1; } \
    || skip "apt-get could not install slurm-wlm and munge"
}

start_munge() {
  if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then return 0; fi   # already running
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  chmod 0755 /run/munge
  [[ -f /etc/munge/munge.key ]] || { dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null; chown munge:munge /etc/munge/munge.key; chmod 0600 /etc/munge/munge.key; }
  runuser -u munge -- /usr/sbin/munged
  started+=(/run/munge/munged.pid)
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return 0; sleep 0.1; done
  echo "slurm smoke test: munged did not start" >&2; exit 2
}

write_conf() {
  local host cpus mem
  host=$(hostname -s)
  cpus=$(nproc)
  mem=$(slurmd -C | grep -o 'RealMemory=[0-9]*' | cut -d= -f2)
  mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
  # A clean controller state: job ids and old jobs of an earlier smoke test do not linger.
  rm -rf /var/spool/slurmctld/*
  cat > /etc/slurm/slurm.conf <<CONF
# Written by mcverify's scripts/slurm/smoke-test.sh: a one-node cluster for the smoke test.
ClusterName=mcverify-smoke
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SlurmUser=root
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=smoke Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
}

start_slurm() {
  write_conf
  slurmctld
  started+=(/run/slurmctld.pid)
  slurmd
  started+=(/run/slurmd.pid)
  for _ in $(seq 120); do
    [[ $(sinfo -h -o %t 2>/dev/null | head -1) == idle ]] && return 0
    sleep 0.5
  done
  echo "slurm smoke test: the node never became idle:" >&2
  sinfo >&2 || true
  tail -n 20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
  exit 2
}

t0=$(date +%s)
if cluster_up; then
  echo "slurm smoke test: using the running cluster ($(sinfo -h -o '%P %D nodes %t' | head -1))"
else
  install_slurm
  start_munge
  start_slurm
  echo "slurm smoke test: one-node cluster up in $(( $(date +%s) - t0 )) s"
fi

rm -rf "$work"; mkdir -p "$work"
t1=$(date +%s)
status=0
MCVERIFY=$bin scripts/slurm/submit.sh "$spec" "$work/sharded" "$n" "$scale" --wait || status=$?
echo "slurm smoke test: $n shards + merge through Slurm in $(( $(date +%s) - t1 )) s (exit $status)"
[[ $status == 0 ]] || { tail -n 5 "$work"/sharded/logs/*.out >&2 || true; exit "$status"; }
if [[ -z $expected ]]; then
  t2=$(date +%s)
  "$bin" run "$spec" --scale "$scale" --out "$work/whole" >/dev/null
  echo "slurm smoke test: the unsharded run took $(( $(date +%s) - t2 )) s"

  expected=$work/whole/result.json
fi
if cmp "$work/sharded/result/result.json" "$expected"; then
  echo "slurm smoke test: PASS: the merged result.json is byte-identical to $expected"
else
  echo "slurm smoke test: FAIL: the merged result.json differs from $expected" >&2
  exit 1
fi
