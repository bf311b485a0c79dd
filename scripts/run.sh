#!/usr/bin/env bash
# Run one command inside the project's environment (venv + overlay + loopback-only DDS).
# Every run gets a ROS_DOMAIN_ID of its own unless the caller set one, so parallel runs on
# one machine (tests, demo, CI) do not see each other.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  # 1..101: the range where Fast DDS's port arithmetic stays valid on Linux.
  export ROS_DOMAIN_ID=$(( ($$ % 100) + 1 ))
fi
# shellcheck disable=SC1091
set +u  # the colcon and venv activation scripts read unset variables
source "$root/scripts/env.sh"
set -u
cd "$root"
exec "$@"
