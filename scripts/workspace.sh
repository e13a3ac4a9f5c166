# Sourced by the scripts: sets FUZZY_SLAM_WS, the catkin workspace, unless the
# caller set it. The default lies beside the checkout, not inside it:
#   ../.fuzzy_slam_ws/NAME-OF-CHECKOUT   (src/fuzzy_slam -> the checkout)
# A workspace inside the checkout it links to is a file-system loop, and
# rosrun's `find -L` says so on every call.
_fs_checkout="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export FUZZY_SLAM_WS="${FUZZY_SLAM_WS:-$(dirname "$_fs_checkout")/.fuzzy_slam_ws/$(basename "$_fs_checkout")}"
unset _fs_checkout
