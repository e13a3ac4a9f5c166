# Source this to use the built package from a shell:
#   source scripts/env.sh   (after scripts/build.sh)
_fs_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_fs_root/scripts/workspace.sh"
_fs_ws="$FUZZY_SLAM_WS"
export PATH="/usr/bin:$PATH"
# shellcheck disable=SC1091
source "$_fs_ws/devel/setup.bash"
export ROS_PACKAGE_PATH="$_fs_ws/src:${ROS_PACKAGE_PATH:-}"
unset _fs_root _fs_ws
