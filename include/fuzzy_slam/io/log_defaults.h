// Which motion model suits a log when the user does not say: the offline
// runner's default, overridable by --param (the sensor profile: sensor_setup.h).
#pragma once

#include <string>

#include "fuzzy_slam/io/log_reader.h"

namespace fuzzy_slam {
namespace io {

// "odometry" when the log has it, else "constant_velocity".
std::string defaultMotionModel(bool has_odometry);

}  // namespace io
}  // namespace fuzzy_slam
