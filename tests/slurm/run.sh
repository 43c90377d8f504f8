#!/usr/bin/env bash
# The job-array path against a real Slurm: installs Slurm and MUNGE from Debian's packages (if
# missing; needs root), starts munged, slurmctld and slurmd as a one-node cluster under a temp
# dir, plans tests/slurm/tiny_sweep.toml with `train plan`, submits its array with
# `sbatch --wait`, runs `train report`, and checks every run against the same sweep run
# locally: the same config, the same metrics.csv outside the timing columns. Stops every daemon
# it started, by pid, however it ends.
#
#   TRAIN=path/to/train bash tests/slurm/run.sh     (default: $CARGO_TARGET_DIR/release/train)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
train="${TRAIN:-${CARGO_TARGET_DIR:-$here/../../target}/release/train}"
[ -x "$train" ] || { echo "slurm test: no train binary at $train (cargo build --release -p train)" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "slurm test: installing slurm-wlm and munge from Debian's packages"
  as_root=()
  if [ "$(id -u)" -ne 0 ]; then
    if ! sudo -n true 2>/dev/null; then
      echo "slurm test: Slurm is not installed and installing it needs root or passwordless sudo;" \
        "run this as root, or install slurm-wlm and munge first (it then runs as any user)" >&2
      exit 2
    fi
    as_root=(sudo -n)
  fi
  if ! command -v apt-get >/dev/null; then
    echo "slurm test: Slurm is not installed and this is not a Debian-like system (no apt-get);" \
      "install slurmctld, slurmd and munged with your package manager, then run it again" >&2
    exit 2
  fi
  "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null
  "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

work="$(mktemp -d /tmp/cep-rl-slurm.XXXXXX)"
chmod 700 "$work"
pids=()
cleanup() {
  local status=$?
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$status" -ne 0 ]; then
    echo "slurm test failed; logs:" >&2
    tail -n 20 "$work"/*.log "$work"/out/*/slurm/* 2>/dev/null >&2 || true
  fi
  rm -rf "$work"
  exit "$status"
}
trap cleanup EXIT

# MUNGE with its own key and socket.
dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge.key"
mkdir -m 700 "$work/munge"
munged --foreground --force --key-file="$work/munge.key" --socket="$work/munge/socket" \
  --pid-file="$work/munge/pid" --seed-file="$work/munge/seed" --log-file="$work/munged.log" \
  >>"$work/munged.log" 2>&1 &
pids+=($!)

host="$(hostname -s)"
cpus="$(nproc)"
mem_mb="$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)"
# Ports of our own, away from a system Slurm's 6817/6818.
port=$((20000 + RANDOM % 20000))
mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<EOF
ClusterName=ceprl
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge/socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
for _ in $(seq 50); do [ -S "$work/munge/socket" ] && break; sleep 0.1; done
slurmctld -D -i -f "$SLURM_CONF" >>"$work/slurmctld.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >>"$work/slurmd.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed)' && break
  sleep 0.2
done
sinfo -h -o %T | grep -qE '^(idle|mixed)' || { echo "slurm test: the node never came up" >&2; exit 1; }
echo "slurm test: one-node cluster up ($host, $cpus CPUs)"

# The sweep planned and run as an array, from the folder the plan is made in.
cp "$here"/tiny_*.toml "$work/"
cd "$work"
dir="$("$train" plan tiny_sweep.toml --out out)"
sbatch --wait --quiet "$dir/sbatch.sh"
"$train" report "$dir" > "$work/report.md" 2>/dev/null
if grep -q "missing or unfinished" "$work/report.md"; then
  echo "slurm test: the array left runs missing or unfinished" >&2; exit 1
fi
# A requeued task finds its run finished and does nothing.
"$train" job "$dir" 0 2>&1 | grep -q "nothing to do"

# The same sweep locally.
"$train" --config tiny_sweep.toml --out local --quiet > /dev/null 2>&1
local_dir="$(ls -d local/tiny_sweep__*)"

learning_columns() {  # metrics.csv without its timing columns
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) keep[i] = ($i !~ /seconds|steps_per_second/) }
           { line = ""; for (i = 1; i <= NF; i++) if (keep[i]) line = line $i ","; print line }' "$1"
}
runs=0
for run in "$dir"/*__seed*; do
  name="$(basename "$run")"
  prefix="${name%__*}"
  twin="$(ls -d "$local_dir/${prefix}__"*)"
  diff <(grep -v '^out_dir' "$run/config.toml") <(grep -v '^out_dir' "$twin/config.toml")
  diff <(learning_columns "$run/metrics.csv") <(learning_columns "$twin/metrics.csv")
  runs=$((runs + 1))
done
[ "$runs" -eq 4 ] || { echo "slurm test: $runs runs, expected 4" >&2; exit 1; }
echo "slurm test: passed ($runs array runs equal to the local sweep's, report complete)"
