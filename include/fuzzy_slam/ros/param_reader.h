// ParamReader: strict, typed reads of private ROS parameters. A parameter of
// the wrong type is an error (ros::NodeHandle::param would silently keep the
// default), and every name read is recorded so that parameters nobody reads
// (typos such as `odom_fame`) can be reported at start-up.
#pragma once

#include <ros/node_handle.h>

#include <set>
#include <string>
#include <vector>

namespace fuzzy_slam {
namespace ros_layer {

class ParamReader {
 public:
  explicit ParamReader(const ros::NodeHandle& private_nh) : nh_(private_nh) {}

  // Each get() leaves `value` unchanged when the parameter is not set, and
  // throws std::invalid_argument naming the parameter when its type is wrong.
  // Integers are accepted where a double is expected.
  bool get(const std::string& name, double& value);
  bool get(const std::string& name, int& value);
  bool get(const std::string& name, bool& value);
  bool get(const std::string& name, std::string& value);
  bool get(const std::string& name, std::vector<double>& value);
  // Any scalar or list of numbers as text ("0.25", "true", "a", "1,2,3"), for
  // tables that parse text themselves (io/mapper_params.h).
  bool getAsText(const std::string& name, std::string& value);

  // Private parameters that exist on the server but were never read.
  std::vector<std::string> unreadParameters() const;
  // "~name" resolved, for messages.
  std::string fullName(const std::string& name) const;

 private:
  bool fetch(const std::string& name, XmlRpc::XmlRpcValue& v);

  ros::NodeHandle nh_;
  std::set<std::string> read_;
};

}  // namespace ros_layer
}  // namespace fuzzy_slam
