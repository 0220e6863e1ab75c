#!/usr/bin/env bash
# The README's main command: set up from nothing if needed, then run the follower in simulation
# on the paper's environment 1 through the full ROS graph, ending with its summary.
# Extra arguments go to the `sim` launcher (e.g. --scenario env2 --real-time-factor 2).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 101 ))}"
echo "run_demo: ROS_DOMAIN_ID=$ROS_DOMAIN_ID (export it in another terminal to watch with ros2)"
exec "$root/install/follower_bringup/lib/follower_bringup/sim" --scenario env1 "$@"
