#!/usr/bin/env bash
# Build fuzzy_slam in a catkin workspace outside the checkout:
#   WS/src/fuzzy_slam -> the checkout. Release flags by default.
# Env: FUZZY_SLAM_WS (workspace dir, default ../.fuzzy_slam_ws/NAME, see
#      scripts/workspace.sh), BUILD_TYPE (Release), JOBS (parallel jobs,
#      default: number of cores).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/workspace.sh"
WS="$FUZZY_SLAM_WS"
BUILD_TYPE="${BUILD_TYPE:-Release}"
JOBS="${JOBS:-$(nproc)}"

mkdir -p "$WS/src"
# catkin writes the test environment (build/catkin_generated/setup_cached.sh)
# at the first configure, with the devel space's Python folder only if that
# folder exists by then; the generated fuzzy_slam.srv module lands there later.
# Without this a fresh workspace's rostests cannot import fuzzy_slam.srv.
mkdir -p "$WS/devel/lib/python3/dist-packages"
if [ ! -e "$WS/src/fuzzy_slam" ]; then
  ln -s "$ROOT" "$WS/src/fuzzy_slam"
fi
# Debian's ROS tools need Debian's python, not a pyenv one that may shadow it.
export PATH="/usr/bin:$PATH"
cd "$WS"
catkin_make -DCMAKE_BUILD_TYPE="$BUILD_TYPE" -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -j"$JOBS" "$@"
