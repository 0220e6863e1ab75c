#!/usr/bin/env bash
# Issue 8 item 7: run the README's test command while two busy-loop processes keep both cores
# busy, and save the outcome (exit status, wall time, load average) in bench/results/.
# Usage: bash scripts/test_under_load.sh [pytest args]
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh >/dev/null
hogs=()
for _ in 1 2; do
  ( while :; do :; done ) &
  hogs+=("$!")
done
trap 'kill "${hogs[@]}" 2>/dev/null' EXIT
start=$(date +%s)
bash scripts/run_tests.sh "$@" 2>&1 | tee /tmp/follower_test_under_load.log
rc=${PIPESTATUS[0]}
end=$(date +%s)
load=$(cut -d' ' -f1-3 /proc/loadavg)
summary=$(grep -E "^(=+ )?[0-9]+ (passed|failed)" /tmp/follower_test_under_load.log | tail -1)
mkdir -p bench/results
python - "$rc" "$((end - start))" "$load" "$summary" "$(nproc)" "$(git rev-parse --short HEAD)" <<'PY'
import json
import sys
rc, wall, load, summary, cores, commit = sys.argv[1:]
out = {'what': 'README test command with two busy-loop processes, one per core',
       'exit_status': int(rc), 'wall_s': int(wall), 'load_average_1_5_15': load,
       'pytest_summary': summary.strip('= '), 'cores': int(cores), 'commit': commit}
json.dump(out, open('bench/results/test_under_load.json', 'w'), indent=2)
print(json.dumps(out, indent=2))
PY
exit "$rc"
