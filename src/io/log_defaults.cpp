#include "fuzzy_slam/io/log_defaults.h"

namespace fuzzy_slam {
namespace io {

std::string defaultMotionModel(bool has_odometry) {
  return has_odometry ? "odometry" : "constant_velocity";
}

}  // namespace io
}  // namespace fuzzy_slam
