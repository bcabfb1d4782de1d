#!/usr/bin/env bash
# `selene sweep` through a real single-node Slurm cluster: munged,
# slurmctld and slurmd (Debian's munge and slurm-wlm) started for this test
# alone, in a private directory with their own socket, ports, state and
# logs, and torn down after it whatever happens. A 4-run sweep goes through
# the slurm backend as a job array; its 4 reports and the aggregate are
# checked, and so is a submission Slurm refuses.
#
#   slurm_sweep_test.sh SELENE_BINARY SOURCE_DIR
#
# Exits 77 (skipped) only where Slurm cannot run here: its commands are not
# installed, or this is not root (slurmd launches jobs as their user).
set -euo pipefail
selene=$1
src=$2

skip() { echo "SKIP: $*"; exit 77; }
for c in munged mungekey munge unmunge slurmctld slurmd sbatch sinfo; do
  command -v "$c" >/dev/null 2>&1 || skip "'$c' is not installed (tools/setup-deps installs munge and slurm-wlm)"
done
[[ $(id -u) -eq 0 ]] || skip "slurmd must run as root to launch jobs; run this test as root"

work=$(mktemp -d /tmp/selene-slurm.XXXXXX)
chmod 755 "$work"  # munged wants its socket's directories open to all (x)
started=()
dump() {
  for f in "$work"/munge/munged.log "$work"/slurmctld.log "$work"/slurmd.log; do
    [[ -f $f ]] && { echo "---- $f (last 30 lines)"; tail -n 30 "$f"; }
  done
  return 0
}
cleanup() {
  local pid
  for pid in "${started[@]}"; do kill "$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    local alive=0
    for pid in "${started[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    ((alive)) || break
    sleep 0.2
  done
  for pid in "${started[@]}"; do kill -9 "$pid" 2>/dev/null || true; done
  [[ -n ${SELENE_KEEP_SLURM_DIR:-} ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; dump; exit 1; }

# ports nobody listens on
free_port() {
  local p
  for _ in $(seq 100); do
    p=$((20000 + RANDOM % 30000))
    if ! ss -Htln "sport = :$p" | grep -q .; then echo "$p"; return 0; fi
  done
  return 1
}

# munge: a fresh key (private), a daemon on a private socket
mkdir -m 700 "$work/munge"
mkdir -m 755 "$work/munge-socket"
mungekey --create --keyfile="$work/munge/munge.key" --force
chmod 600 "$work/munge/munge.key"
sock="$work/munge-socket/munge.socket"
munged --socket="$sock" --key-file="$work/munge/munge.key" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed" || fail "munged did not start"
started+=("$(cat "$work/munge/munged.pid")")
munge -S "$sock" -n | unmunge -S "$sock" >/dev/null || fail "munge credentials do not round-trip"

# slurm.conf: this host as controller and the one compute node, on loopback
host=$(hostname -s)
ctld_port=$(free_port) || fail "no free port"
slurmd_port=$(free_port) || fail "no free port"
[[ $ctld_port != "$slurmd_port" ]] || slurmd_port=$((ctld_port + 1))
cpus=$(nproc)
mkdir -p "$work/state" "$work/spool"
cat >"$work/slurm.conf" <<EOF
ClusterName=selene
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
InactiveLimit=0
MinJobAge=30
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf

t0=$(date +%s)
slurmctld -D -i >"$work/slurmctld.out" 2>&1 &
started+=($!)
slurmd -D >"$work/slurmd.out" 2>&1 &
started+=($!)
state=""
for _ in $(seq 150); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n 1 || true)
  [[ $state == idle ]] && break
  for pid in "${started[@]}"; do kill -0 "$pid" 2>/dev/null || { cat "$work"/slurmctld.out "$work"/slurmd.out; fail "a Slurm daemon exited"; }; done
  sleep 0.2
done
[[ $state == idle ]] || fail "the node did not come up idle (state '$state')"
echo "slurm: node $host idle after $(( $(date +%s) - t0 )) s (slurmctld port $ctld_port, slurmd port $slurmd_port)"

# a 4-run sweep through the slurm backend
cat >"$work/sweep.yaml" <<EOF
name: slurm_test
scenario: $src/tools/scenarios/south_pole_power.yaml
runs: 4
seed: 31
set: {time.duration_s: 60, log.level: warn}
backend: {kind: slurm, partition: debug, time_limit: "00:05:00"}
parameters:
  power.consumer.hotel_load_w: {distribution: uniform, low: 250, high: 400}
  power.consumer.mass_kg: {distribution: normal, mean: 3000, sd: 150, low: 2500, high: 3500}
figures: [energy_consumed_Wh, battery_soc_final, distance_m]
EOF
t1=$(date +%s)
"$selene" sweep "$work/sweep.yaml" --out "$work/out" || fail "the sweep through Slurm failed (exit $?)"
echo "slurm: 4-run sweep through the job array in $(( $(date +%s) - t1 )) s"
for i in 0 1 2 3; do
  run=$(printf '%04d' "$i")
  [[ -s $work/out/runs/$run/report.json ]] || fail "run $run wrote no report.json"
  grep -q '"ok": true' "$work/out/runs/$run/run.json" || fail "run $run is not ok: $(cat "$work/out/runs/$run/run.json")"
  [[ -f $work/out/slurm/task-$i.out ]] || fail "array task $i left no Slurm output: it did not run through Slurm"
  grep -q "^run $run: ok" "$work/out/slurm/task-$i.out" || fail "array task $i: $(cat "$work/out/slurm/task-$i.out")"
done
grep -q '"kind": "slurm"' "$work/out/sweep.json" || fail "sweep.json does not name the slurm backend"
grep -Eq '"job_id": "[0-9]+"' "$work/out/sweep.json" || fail "sweep.json has no Slurm job id"
grep -q '"runs_ok": 4' "$work/out/sweep.json" || fail "sweep.json: not 4 runs ok"
grep -q '"runs_failed": 0' "$work/out/sweep.json" || fail "sweep.json: failed runs"
grep -q '^| energy_consumed_Wh | .* | 4 / 0 |$' "$work/out/summary.md" || fail "summary.md: $(cat "$work/out/summary.md")"
# the same run drawn and run locally: the same parameters and figures
"$selene" sweep "$work/sweep.yaml" --out "$work/local" --task 2 >/dev/null || fail "local --task 2 failed"
diff <(grep -A3 '"parameters"' "$work/out/runs/0002/run.json") <(grep -A3 '"parameters"' "$work/local/runs/0002/run.json") \
  || fail "the Slurm task and the local run drew different parameters"
diff <(grep '"energy_consumed_Wh"' "$work/out/runs/0002/report.json") \
     <(grep '"energy_consumed_Wh"' "$work/local/runs/0002/report.json") || fail "different energy for the same draws"

# runs that fail inside their array tasks are recorded and counted, not fatal:
# a start 60 s before the end of the ephemeris range leaves it
sed -e 's/^runs: 4/runs: 2/' -e 's/^set: {/set: {time.epoch_utc: "2100-12-31T23:59:30Z", /' "$work/sweep.yaml" >"$work/late.yaml"
code=0
"$selene" sweep "$work/late.yaml" --out "$work/late" >/dev/null 2>&1 || code=$?
[[ $code == 3 ]] || fail "a sweep whose runs all fail exited $code, not 3"
grep -q '"runs_failed": 2' "$work/late/sweep.json" || fail "sweep.json: the 2 failed runs are not counted"
grep -q 'leaves the ephemeris range' "$work/late/runs/0001/run.json" || fail "run.json lacks the run's error: $(cat "$work/late/runs/0001/run.json")"
grep -q '"sbatch_exit_code": 3' "$work/late/sweep.json" || fail "sweep.json: sbatch's exit code is not the tasks' 3"
echo "slurm: 2 runs failing inside their array tasks recorded and counted"

# a submission Slurm refuses is one clear error
sed 's/partition: debug/partition: nosuch/' "$work/sweep.yaml" >"$work/bad.yaml"
if out=$("$selene" sweep "$work/bad.yaml" --out "$work/bad" 2>&1); then fail "a submission to a partition that does not exist succeeded"; fi
grep -q "backend slurm: the submission failed (sbatch exit code 1): .*nvalid partition" <<<"$out" || fail "unclear error: $out"
echo "slurm: refused submission reported: ${out##*error: }"
echo "PASS: slurm sweep test in $(( $(date +%s) - t0 )) s"
