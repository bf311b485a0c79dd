# Source me (bash): `source scripts/env.sh` gives a shell with the venv active, the colcon
# overlay (install/) sourced and DDS restricted to this machine. Run scripts/setup.sh first
# (or `make setup`). Override ROS_DOMAIN_ID before sourcing to pick another domain.
_arm_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -f "$_arm_root/install/setup.bash" ] || [ ! -x "$_arm_root/.venv/bin/python" ]; then
  echo "env.sh: not set up yet; run 'make setup' in $_arm_root first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_arm_root/.venv/bin/activate"
# The wheels' rclpy looks for its middleware and message libraries through the venv.
export AMENT_PREFIX_PATH="$_arm_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$_arm_root/.venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
# shellcheck disable=SC1091
source "$_arm_root/install/setup.bash"
# DDS stays on loopback: discovery range LOCALHOST and a Fast DDS profile that only allows
# the loopback interface and shared memory (see README "Several machines" to open it up).
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-$_arm_root/config/fastdds_loopback.xml}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
export ARM_TRAJ_PLANNER_ROOT="$_arm_root"
unset _arm_root
