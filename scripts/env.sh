# Source me: puts the workspace's venv, the ROS 2 Jazzy wheels and the built packages on the paths.
# bash scripts/setup.sh must have run once (the two README commands do that).
_follower_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_follower_root/.venv/bin/activate"
# The PyPI wheels install ROS packages into the venv but do not register it with ament_index.
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$VIRTUAL_ENV:"*) ;;
  *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac
if [ -f "$_follower_root/install/local_setup.bash" ]; then
  # colcon's scripts read unset variables: relax `set -u` of a calling script while they run.
  case $- in *u*) _follower_nounset=1; set +u ;; *) _follower_nounset= ;; esac
  # shellcheck disable=SC1091
  COLCON_CURRENT_PREFIX="$_follower_root/install" source "$_follower_root/install/local_setup.bash"
  [ -n "$_follower_nounset" ] && set -u
  unset _follower_nounset
fi
# No ros2cli on PyPI: without a real `ros2`, put the project's stand-in (tools/ros2lite) on PATH.
if ! command -v ros2 >/dev/null 2>&1; then
  export PATH="$_follower_root/scripts/bin:$PATH"
fi
# Keep DDS discovery on this machine unless the user asks otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export FOLLOWER_ROOT="$_follower_root"
unset _follower_root
