#!/usr/bin/env bash
# The one list of Debian packages fuzzy_slam needs to build, run and test.
# Used by the README's commands and by .ci/run. Idempotent: apt-get runs only
# when something is missing, and `apt-get update` runs once before it.
set -euo pipefail

PACKAGES=(
  # build tools
  build-essential cmake pkg-config catkin python3-catkin-pkg ros-message-generation
  # ROS 1 core: roscpp, roslaunch, rostopic, rosbag, rostest
  ros-core-dev libroscpp-dev librosconsole-dev libstd-msgs-dev python3-rospy
  python3-roslaunch python3-rostopic python3-rosnode python3-rosservice python3-rosparam
  python3-rosgraph python3-rosunit librostest-dev python3-rostest
  # rosrun, roscd; tf's command-line tools (tf_echo, view_frames, tf_monitor)
  rosbash tf-tools
  librosbag-dev python3-rosbag libroslz4-dev libbz2-dev
  # nodelet and pluginlib (Debian's ROS 1 uses ROS 2's pluginlib headers)
  libnodeletlib-dev libnodeletlib-tools libnodelet-dev python3-nodelet pluginlib-dev
  # tf2
  libtf2-dev libtf2-ros-dev libtf2-geometry-msgs-dev libtf2-eigen-dev libtf2-msgs-dev
  python3-tf2-ros python3-tf2-msgs
  # messages (C++ and Python)
  libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev libstd-srvs-dev
  libvisualization-msgs-dev libdiagnostic-msgs-dev
  python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-std-srvs
  python3-std-msgs python3-visualization-msgs python3-diagnostic-msgs
  liblaser-geometry-dev libdiagnostic-updater-dev
  # rviz
  rviz librviz-dev
  # MRPT 2.5 (driver, poses, containers, obs) and its data sets
  libmrpt-dev mrpt-apps mrpt-common
  # math, images, tests, benchmarks
  libeigen3-dev libopencv-dev libgtest-dev libbenchmark-dev zlib1g-dev python3-numpy python3-yaml
  # headless rviz check: Xvfb, a window dump and a converter to PNG
  xvfb x11-apps imagemagick
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi

echo "install_deps: installing ${#missing[@]} missing package(s): ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
    SUDO="sudo"
  else
    echo "install_deps: not root and no password-less sudo." >&2
    echo "  Run as root:  sudo $0" >&2
    echo "  or install by hand:  sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
echo "install_deps: done"
