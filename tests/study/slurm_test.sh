#!/usr/bin/env bash
# graspd study slurm against a REAL single-node Slurm (Debian's slurm-wlm and munge): starts
# munged, slurmctld and slurmd in a temporary folder with their own key, slurm.conf and ports,
# submits the study's job array and its collect step (afterok), waits, and compares the merged
# table with a local run of the same study. Stops every daemon it started. Needs root (slurmd
# runs jobs as their user); exits 77 (skipped) without root or without the packages.
set -euo pipefail
graspd=${GRASPD_BIN:?set GRASPD_BIN to the graspd binary}
here=$(cd "$(dirname "$0")" && pwd)
study=$here/data/hold_small.yaml
fail() { echo "FAIL: $*" >&2; [[ -n ${T:-} ]] && tail -n 20 "$T"/log/*.log >&2 || true; exit 1; }

# GRASPD_REQUIRE_SLURM=1 (scripts/test.sh as root, where setup.sh installed Slurm): a missing
# tool fails the test instead of skipping it, so CI cannot pass without the real Slurm run.
skip() { if [[ ${GRASPD_REQUIRE_SLURM:-0} == 1 ]]; then fail "$* (GRASPD_REQUIRE_SLURM=1)"; fi; echo "skip: $*"; exit 77; }
if [[ $(id -u) != 0 ]]; then skip "the Slurm test needs root"; fi
for tool in munged mungekey slurmctld slurmd sbatch squeue scontrol; do
  command -v "$tool" > /dev/null || skip "$tool not found (scripts/setup.sh installs slurm-wlm and munge)"
done

T=$(mktemp -d /tmp/graspd-slurm.XXXXXX)
chmod 755 "$T"
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log"
chmod 700 "$T/munge"
export SLURM_CONF=$T/slurm.conf
cleanup() {
  # Stop what this test started, by its pid files (never by name: other Slurms may run here).
  scontrol shutdown > /dev/null 2>&1 || true
  for f in "$T/slurmctld.pid" "$T/slurmd.pid"; do
    if [[ -s $f ]]; then
      pid=$(cat "$f")
      for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
      kill "$pid" 2> /dev/null || true
    fi
  done
  munged --stop --socket="$T/munge/munge.sock" > /dev/null 2>&1 || true
  rm -rf "$T"
}
trap cleanup EXIT

# Free TCP ports for slurmctld and slurmd (a port nobody answers on).
port() {
  local p
  while :; do
    p=$((20000 + RANDOM % 20000))
    (exec 3<> "/dev/tcp/127.0.0.1/$p") 2> /dev/null || { echo "$p"; return; }
  done
}
ctld_port=$(port)
slurmd_port=$(port)
while [[ $slurmd_port == "$ctld_port" ]]; do slurmd_port=$(port); done
node=$(hostname -s)

mungekey --create --keyfile="$T/munge/munge.key" --force > /dev/null
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.sock" --pid-file="$T/munge/munged.pid" \
  --seed-file="$T/munge/munged.seed" --log-file="$T/log/munged.log"

cat > "$SLURM_CONF" << EOF
ClusterName=graspdtest
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$node CPUs=2 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -f "$SLURM_CONF" -i
slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do
  sinfo -h -o '%T' 2> /dev/null | grep -q -E '^idle' && break
  sleep 0.2
done
sinfo -h -o '%T' | grep -q -E '^idle' || fail "the Slurm node did not come up: $(sinfo 2>&1)"
echo "slurm up: controller on port $ctld_port, node $node"

echo "== a local run of the study"
"$graspd" study run "$study" --out "$T/local" --jobs 2 2> /dev/null

echo "== the same study as a Slurm job array of 3 tasks and a collect step"
"$graspd" study slurm "$study" --tasks 3 --out "$T/cluster" --graspd "$graspd" > /dev/null
grep -q '^#SBATCH --array=0-2$' "$T/cluster/study.sbatch" || fail "study.sbatch: $(cat "$T/cluster/study.sbatch")"
ids=$(bash "$T/cluster/submit.sh")
array=$(sed -E 's/^array ([0-9]+) collect ([0-9]+)$/\1/' <<< "$ids")
collect=$(sed -E 's/^array ([0-9]+) collect ([0-9]+)$/\2/' <<< "$ids")
[[ $array =~ ^[0-9]+$ && $collect =~ ^[0-9]+$ ]] || fail "submit.sh printed '$ids'"
scontrol show job "$collect" | grep -q "Dependency=afterok:${array}" || fail "the collect job does not depend on the array"
for _ in $(seq 1200); do
  [[ -z $(squeue -h -j "$array,$collect" 2> /dev/null) ]] && break
  sleep 0.5
done
[[ -z $(squeue -h -j "$array,$collect") ]] || fail "the jobs did not finish in 10 min: $(squeue)"
for job in "$array" "$collect"; do
  states=$(scontrol show job "$job" | grep -o 'JobState=[A-Z_]*' | sort -u)
  [[ $states == "JobState=COMPLETED" ]] || fail "job $job: $states; logs: $(cat "$T"/cluster/slurm-logs/* 2>&1)"
done
[[ $(ls "$T/cluster/slurm-logs/" | grep -c -E "^graspd-hold_small-${array}_[0-2]\.out$") == 3 ]] || fail "expected 3 task logs"

echo "== the merged table equals the local one (but for wall_s)"
[[ -s $T/cluster/results.csv ]] || fail "the collect step wrote no results.csv"
diff <(sed -E 's/,[^,]*$//' "$T/local/results.csv") <(sed -E 's/,[^,]*$//' "$T/cluster/results.csv") ||
  fail "the Slurm study's table differs from the local run's"
[[ $(tail -n +2 "$T/cluster/results.csv" | wc -l) == 8 ]] || fail "expected 8 rows"
echo "PASS"
