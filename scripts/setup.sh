#!/usr/bin/env bash
# One-time (and idempotent) set-up: a local venv with the pinned dependencies, then a colcon
# build of the workspace. Re-running it when nothing changed takes a few seconds.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

python_bin="${FOLLOWER_PYTHON:-python3.11}"
if ! command -v "$python_bin" >/dev/null 2>&1; then
  echo "setup: $python_bin not found; the ROS 2 Jazzy wheels need CPython 3.11" >&2
  exit 1
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $python_bin"
  "$python_bin" -m venv .venv
fi
touch .venv/COLCON_IGNORE

want="$(sha256sum requirements.txt | cut -d' ' -f1)"
if [ "$(cat .venv/.requirements.sha256 2>/dev/null)" != "$want" ]; then
  echo "setup: installing requirements.txt into .venv (first time: about a minute)"
  # The index mirrors of this machine print a warning per package; keep real errors only.
  .venv/bin/pip install --quiet --disable-pip-version-check -r requirements.txt 2>&1 \
    | { grep -v "^WARNING: Location" || true; }
  [ "${PIPESTATUS[0]}" -eq 0 ] || { echo "setup: pip install failed" >&2; exit 1; }
  echo "$want" > .venv/.requirements.sha256
fi

# Build only when a package file changed since the last successful build.
packages=(src src/follower_ros follower_bringup follower_perception follower_planner follower_control follower_drivers)
sources_hash="$(find "${packages[@]}" -type f -not -path '*/__pycache__/*' -not -name '*.pyc' \
  -not -path '*.egg-info*' -print0 | sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1)"
if [ "$(cat install/.sources.sha256 2>/dev/null)" != "$sources_hash" ]; then
  echo "setup: colcon build"
  mkdir -p log
  # shellcheck disable=SC1091
  source scripts/env.sh
  colcon --log-base log build --symlink-install --base-paths "${packages[@]}" \
    --event-handlers console_cohesion- summary+ > log/colcon_build.out 2>&1 \
    || { cat log/colcon_build.out >&2; exit 1; }
  echo "$sources_hash" > install/.sources.sha256
fi
echo "setup: workspace ready (source scripts/env.sh to use it)"
