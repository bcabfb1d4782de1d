#!/usr/bin/env bash
# Loop jitter at 1 kHz, idle and with both cores loaded by two busy
# processes, for the loop settings that matter. Prints one line per case.
#   tools/bench/loop_jitter.sh [DURATION_S]   (default 30)
set -euo pipefail
cd "$(dirname "$0")/../.."
duration=${1:-30}
selene=build/selene
[[ -x $selene ]] || { echo "build first: tools/build" >&2; exit 1; }
command -v stress-ng >/dev/null || { echo "stress-ng missing: tools/setup-deps" >&2; exit 1; }

cases=(
  "default (sleep, spin 150 us)|--spin-us 150"
  "SCHED_FIFO 80, spin 150 us|--spin-us 150 --priority 80"
  "SCHED_FIFO 80, spin 150 us, naps 200 us|--spin-us 150 --priority 80 --nap-us 200"
  "SCHED_FIFO 80, spin 900 us|--spin-us 900 --priority 80"
)
printf '%-8s %-42s %9s %9s %9s %9s %7s\n' load case p50_us p99_us p999_us max_us misses
for load in idle loaded; do
  for c in "${cases[@]}"; do
    name=${c%%|*}; args=${c#*|}
    pid=
    if [[ $load == loaded ]]; then
      stress-ng --cpu 2 --timeout "$((duration + 5))s" >/dev/null 2>&1 & pid=$!
      sleep 1
    fi
    # shellcheck disable=SC2086
    out=$($selene --log-level error bench loop --rate 1000 --duration "$duration" --json $args)
    [[ -n $pid ]] && { kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; }
    python3 - "$load" "$name" "$out" <<'PY'
import json, sys
load, name, j = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
q = j["jitter_us"]
print(f'{load:<8} {name:<42} {q["p50"]:9.1f} {q["p99"]:9.1f} {q["p999"]:9.1f} {q["max"]:9.1f} {j["deadline_misses"]:7d}')
PY
  done
done

# The machine's own floor, if rt-tests is installed: cyclictest at the same
# rate, SCHED_FIFO 80, memory locked, sleeping only (no spin).
if command -v cyclictest >/dev/null; then
  hist=$(mktemp)
  cyclictest -m -p80 -i1000 -D"${duration}" -q -h 10000 --histfile="$hist" >/dev/null 2>&1 || true
  python3 - "$hist" <<'PY'
import sys
rows = [l.split() for l in open(sys.argv[1]) if l[:1].isdigit()]
counts = [(int(r[0]), int(r[1])) for r in rows]
total = sum(c for _, c in counts)
mx = next((l.split()[-1] for l in open(sys.argv[1]) if l.startswith("# Max Latencies")), "?")
acc, q = 0, {}
for us, c in counts:
    acc += c
    for p in (0.5, 0.99, 0.999):
        if p not in q and acc >= p * total:
            q[p] = us
print(f'{"idle":<8} {"cyclictest -p80 -m (reference, 1 us bins)":<42} {q.get(0.5, 0):9.1f} {q.get(0.99, 0):9.1f} '
      f'{q.get(0.999, 0):9.1f} {float(mx):9.1f} {"-":>7}')
PY
  rm -f "$hist"
fi
