// RosOptions: every setting of the ROS layer in one struct with its defaults,
// read ONCE from the nodelet's private parameters at start-up. Anything
// invalid is reported there (std::invalid_argument naming the parameter), so
// that a wrong launch file fails loudly instead of mapping with surprises.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/pose2d.h"

namespace ros {
class NodeHandle;
}

namespace fuzzy_slam {
namespace ros_layer {

enum class InputMode { Topic, Driver };
InputMode inputModeFromString(const std::string& name);  // throws std::invalid_argument
std::string toString(InputMode m);

// How the driver thread talks to a Hokuyo and how it recovers.
struct DriverOptions {
  std::string port = "/dev/ttyACM0";  // serial device (used when ip_address is empty)
  std::string ip_address;             // non-empty: Ethernet (or an emulator on TCP)
  int ip_port = 10940;
  // No scan for this long while connected = the device went away (s).
  double timeout = 1.0;
  // Reconnection back-off: first delay, doubled after every failed attempt up to the maximum (s).
  double reconnect_delay_min = 0.5;
  double reconnect_delay_max = 8.0;
};

struct RosOptions {
  InputMode input_mode = InputMode::Topic;
  DriverOptions driver;

  // Frames. An empty odom_frame means there is no odometry: the nodelet then
  // broadcasts map -> base_frame instead of map -> odom.
  std::string map_frame = "map";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  // Frame of the scans published in driver mode (topic mode uses the
  // header.frame_id of each LaserScan).
  std::string laser_frame = "laser";

  // Laser pose on the robot: looked up on tf (base_frame -> laser frame) or,
  // when laser_pose_from_tf is false, taken from laser_x/y/yaw and broadcast
  // as a static transform.
  bool laser_pose_from_tf = true;
  Pose2D laser_pose;

  double tf_timeout = 0.2;                 // s, how long a lookup may wait
  double transform_publish_period = 0.05;  // s; also how far ahead map->odom is stamped
  double map_update_interval = 2.0;        // s between map publications
  // Cells of the published `map` at most (0: no bound): a larger map goes out
  // at a multiple of the resolution (io::occupancyStep); ~dynamic_map and
  // save_map keep the full one (one byte per cell in a message).
  int map_max_cells = 16 * 1024 * 1024;
  int scan_queue_size = 50;
  // An output (the map timer, dynamic_map, save_map) draws what a loop
  // correction left stale in squares of this side (m), one per hold of the
  // mapper lock, the scans waiting going between them.
  double map_draw_part_size = 12.8;
  // A cmd_vel older than this counts as zero (s) for the commanded-velocity model.
  double cmd_vel_timeout = 0.5;
  // Default directory/prefix of save_map when the request's path is empty.
  std::string map_file_prefix = "fuzzy_map";
  // A state file (issue 21) loaded at start when it exists (required, and
  // required to load, with mapper/mode localization), and the default path
  // of save_state / load_state.
  std::string state_file;

  // The mapper's own parameters, by the names of mapperParameters()
  // (~sensor/profile, ~registration/window_xy, ~mapper/motion_model, ...),
  // and those of them that were set, as name/value pairs: the sensor setup
  // (io/sensor_setup.h) applies them again over the profile it picks.
  MapperOptions mapper;
  std::vector<std::pair<std::string, std::string>> mapper_params;
};

// Throws std::invalid_argument with a message naming the bad parameter.
void validate(const RosOptions& o);

// Reads all parameters under `private_nh`, checks their types and values, and
// logs an error (ROS_ERROR, not fatal) naming each parameter there it does not
// know (typos). Throws std::invalid_argument on any invalid value.
RosOptions loadRosOptions(const ros::NodeHandle& private_nh);

}  // namespace ros_layer
}  // namespace fuzzy_slam
