#!/usr/bin/env bash
# Everything a fresh machine needs to pass the tests: install the Debian
# packages, build, run every gtest and rostest, and print one line
# `N passed, N failed` counted from the result XML files.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/workspace.sh"
WS="$FUZZY_SLAM_WS"

bash "$ROOT/scripts/install_deps.sh"
bash "$ROOT/scripts/build.sh"

export PATH="/usr/bin:$PATH"
# setup.bash reads unset variables: not under `set -u`.
set +u
# shellcheck disable=SC1091
source "$WS/devel/setup.bash"
set -u
export ROS_PACKAGE_PATH="$WS/src:${ROS_PACKAGE_PATH:-}"
# Tests start their own roscore (rostest) on a port of their own, so a
# roscore the user has running is not disturbed. Two test runs on one machine
# need their own FUZZY_SLAM_TEST_MASTER and FUZZY_SLAM_TEST_TCP_PORT (the
# emulated URG's TCP port of driver_sim_tcp.test, default 10947).
export ROS_MASTER_URI="${FUZZY_SLAM_TEST_MASTER:-http://localhost:11411}"
export ROS_HOME="${ROS_HOME:-$WS/ros_home}"
mkdir -p "$ROS_HOME"

RESULTS="$WS/build/test_results"
rm -rf "$RESULTS"
cd "$WS"
# -j1 for the test run: rostests start roscores and nodelet managers.
set +e
catkin_make run_tests -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -j"${JOBS:-$(nproc)}" 2>&1 | tee "$WS/test_output.log" \
  | grep -E '^\[ *(RUN|OK|FAILED|PASSED|SKIPPED) |Failure|error:|\[ROSTEST\]|SUMMARY|Ran [0-9]+ test|FAILURE|ERROR' || true
set -e
python3 "$ROOT/scripts/count_results.py" "$RESULTS"
