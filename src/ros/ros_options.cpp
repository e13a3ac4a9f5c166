#include "fuzzy_slam/ros/ros_options.h"

#include <ros/console.h>
#include <ros/node_handle.h>

#include <cmath>
#include <stdexcept>

#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/ros/param_reader.h"

namespace fuzzy_slam {
namespace ros_layer {

InputMode inputModeFromString(const std::string& name) {
  if (name == "topic") return InputMode::Topic;
  if (name == "driver") return InputMode::Driver;
  throw std::invalid_argument("parameter input_mode must be 'topic' or 'driver', got '" + name +
                              "'");
}

std::string toString(InputMode m) {
  return m == InputMode::Driver ? "driver" : "topic";
}

namespace {

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

void requirePositive(double v, const char* name) {
  require(std::isfinite(v) && v > 0.0,
          std::string("parameter ") + name + " must be > 0, got " + std::to_string(v));
}

void requireFrame(const std::string& f, const char* name, bool may_be_empty) {
  require(may_be_empty || !f.empty(), std::string("parameter ") + name + " must not be empty");
  // tf2 rejects frame ids with a leading slash.
  require(f.empty() || f[0] != '/', std::string("parameter ") + name +
                                        " must not start with '/' (tf2 frame ids), got '" + f +
                                        "'");
}

// The mapper's parameters come from the one table shared with the offline
// runner (parameter_table.h, parsed by io/mapper_params.h), under the same
// names, so a launch file and a --param line say the same thing.
void loadMapperParameters(ParamReader& p, MapperOptions& m,
                          std::vector<std::pair<std::string, std::string>>& given) {
  for (const auto& param : mapperParameters()) {
    std::string value;
    if (p.getAsText(param.name, value)) given.emplace_back(param.name, value);
  }
  try {
    io::applyParams(m, given);
  } catch (const std::invalid_argument& e) {
    // The table names parameters relative to the node; say where they live.
    throw std::invalid_argument(std::string(e.what()) + " (mapper parameters under " +
                                p.fullName("") + "/)");
  }
}

}  // namespace

void validate(const RosOptions& o) {
  const DriverOptions& d = o.driver;
  if (o.input_mode == InputMode::Driver) {
    require(!d.ip_address.empty() || !d.port.empty(),
            "driver mode needs parameter port (serial device) or ip_address");
    require(d.ip_port > 0 && d.ip_port < 65536,
            "parameter ip_port must be in 1..65535, got " + std::to_string(d.ip_port));
  }
  requirePositive(d.timeout, "driver_timeout");
  requirePositive(d.reconnect_delay_min, "reconnect_delay_min");
  require(d.reconnect_delay_max >= d.reconnect_delay_min,
          "parameter reconnect_delay_max must be >= reconnect_delay_min");
  requireFrame(o.map_frame, "map_frame", false);
  requireFrame(o.odom_frame, "odom_frame", true);
  requireFrame(o.base_frame, "base_frame", false);
  requireFrame(o.laser_frame, "laser_frame", false);
  require(o.map_frame != o.base_frame && o.map_frame != o.odom_frame,
          "parameters map_frame, odom_frame and base_frame must differ");
  require(o.odom_frame != o.base_frame, "parameters odom_frame and base_frame must differ");
  require(std::isfinite(o.laser_pose.x) && std::isfinite(o.laser_pose.y) &&
              std::isfinite(o.laser_pose.theta),
          "parameters laser_x, laser_y, laser_yaw must be finite");
  requirePositive(o.tf_timeout, "tf_timeout");
  requirePositive(o.transform_publish_period, "transform_publish_period");
  requirePositive(o.map_update_interval, "map_update_interval");
  require(o.map_max_cells >= 0, "parameter map_max_cells must be >= 0 (0: no bound)");
  require(o.scan_queue_size >= 1, "parameter scan_queue_size must be >= 1");
  requirePositive(o.map_draw_part_size, "map_draw_part_size");
  requirePositive(o.cmd_vel_timeout, "cmd_vel_timeout");
  if (o.mapper.motion_model == MotionModel::Odometry)
    require(!o.odom_frame.empty(),
            "mapper/motion_model odometry needs odom_frame; set odom_frame or choose "
            "mapper/motion_model "
            "cmd_vel, constant_velocity or none");
  // Localization has no map of its own: a missing state is an error, not a new map.
  if (o.mapper.mode == MapperMode::Localization)
    require(!o.state_file.empty(),
            "mapper/mode localization needs parameter state_file (a map saved with ~save_state "
            "or fuzzy_slam_offline --save-state)");
  validate(o.mapper);
}

RosOptions loadRosOptions(const ros::NodeHandle& private_nh) {
  RosOptions o;
  ParamReader p(private_nh);

  std::string mode = toString(o.input_mode);
  p.get("input_mode", mode);
  o.input_mode = inputModeFromString(mode);
  p.get("port", o.driver.port);
  p.get("ip_address", o.driver.ip_address);
  p.get("ip_port", o.driver.ip_port);
  p.get("driver_timeout", o.driver.timeout);
  p.get("reconnect_delay_min", o.driver.reconnect_delay_min);
  p.get("reconnect_delay_max", o.driver.reconnect_delay_max);

  p.get("map_frame", o.map_frame);
  p.get("odom_frame", o.odom_frame);
  p.get("base_frame", o.base_frame);
  p.get("laser_frame", o.laser_frame);
  p.get("laser_pose_from_tf", o.laser_pose_from_tf);
  double lx = o.laser_pose.x, ly = o.laser_pose.y, lyaw = o.laser_pose.theta;
  p.get("laser_x", lx);
  p.get("laser_y", ly);
  p.get("laser_yaw", lyaw);
  o.laser_pose = Pose2D(lx, ly, lyaw);

  p.get("tf_timeout", o.tf_timeout);
  p.get("transform_publish_period", o.transform_publish_period);
  p.get("map_update_interval", o.map_update_interval);
  p.get("map_max_cells", o.map_max_cells);
  // The thresholds on eq. (7) that the ternary map had before its evidence
  // rule: a launch file still setting them would not get what it asks for.
  for (const char* old : {"occupied_threshold", "free_threshold"}) {
    std::string ignored;
    if (p.getAsText(old, ignored))
      throw std::invalid_argument(std::string("parameter ") + old +
                                  " is gone: the ternary map follows each cell's hit rate, set "
                                  "occupancy/occupied_thresh and occupancy/free_thresh "
                                  "(docs/ros_interface.md)");
  }
  p.get("scan_queue_size", o.scan_queue_size);
  p.get("map_draw_part_size", o.map_draw_part_size);
  p.get("cmd_vel_timeout", o.cmd_vel_timeout);
  p.get("map_file_prefix", o.map_file_prefix);
  p.get("state_file", o.state_file);

  loadMapperParameters(p, o.mapper, o.mapper_params);

  validate(o);
  for (const auto& name : p.unreadParameters())
    ROS_ERROR(
        "fuzzy_slam: parameter %s is not a fuzzy_slam parameter (typo?); ignored. GMapping, "
        "hector_mapping and slam_toolbox names: docs/migration.md in the fuzzy_slam package",
        name.c_str());
  return o;
}

}  // namespace ros_layer
}  // namespace fuzzy_slam
