#!/usr/bin/env bash
# The README's test command as a new user meets it: clone this repository's HEAD into an empty
# folder (no .venv, no build, no ../shared beside it), run `bash scripts/run_tests.sh` there and
# save the outcome (exit status, wall time including the set-up, pytest's summary and time, the
# load average) in bench/results/test_fresh_clone.json.
# Usage: bash scripts/test_fresh_clone.sh [pytest args]
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
git clone --quiet "$root" "$work/follower"
cd "$work/follower"
log="$work/run_tests.log"
start=$(date +%s)
bash scripts/run_tests.sh "$@" 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
end=$(date +%s)
load=$(cut -d' ' -f1-3 /proc/loadavg)
summary=$(grep -E "^(=+ )?[0-9]+ (passed|failed)" "$log" | tail -1)
python3 - "$rc" "$((end - start))" "$load" "$summary" "$(nproc)" "$(git rev-parse --short HEAD)" \
    "$root/bench/results/test_fresh_clone.json" <<'PY'
import json
import re
import sys
rc, wall, load, summary, cores, commit, out_file = sys.argv[1:]
pytest_s = re.search(r'in ([0-9.]+)s', summary)
out = {'what': 'README test command in a fresh clone: set-up from nothing, then every test',
       'exit_status': int(rc), 'wall_s': int(wall),
       'pytest_s': float(pytest_s.group(1)) if pytest_s else None,
       'pytest_summary': summary.strip('= '), 'load_average_1_5_15': load,
       'cores': int(cores), 'commit': commit}
json.dump(out, open(out_file, 'w'), indent=2)
print(json.dumps(out, indent=2))
PY
exit "$rc"
