#!/usr/bin/env bash
# The README's test command: set up from nothing if needed, then run every test.
# Each run gets its own ROS domain so that parallel runs do not see each other's topics.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 1 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
echo "run_tests: ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
# Two workers by default (the machines have two cores); FOLLOWER_TEST_WORKERS=0 runs in one
# process. Each worker takes its own band of ROS domains (test/integration/conftest.py).
workers="${FOLLOWER_TEST_WORKERS:-2}"
if [ "$workers" = "0" ]; then
  exec python -m pytest --durations=20 "$@"
fi
exec python -m pytest -n "$workers" --dist loadgroup --durations=20 "$@"
