// Motion prediction: the rough estimate of the motion between scans that the
// paper takes from the "current moving command" and that seeds the search.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

// Parameter mapper/motion_model; CmdVel predicts from the velocity commanded
// on cmd_vel (geometry_msgs/Twist), the paper's "current moving command".
enum class MotionModel { Odometry, CmdVel, ConstantVelocity, None };
MotionModel motionModelFromString(const std::string& name);  // throws std::invalid_argument
std::string toString(MotionModel m);
// "odometry", "cmd_vel", "constant_velocity", "none": the names toString() gives.
std::vector<std::string> motionModelNames();

// Predicts the robot (base) pose at a new scan from the last estimate.
class MotionPredictor {
 public:
  // Velocity-based predictions extrapolate over at most `max_gap` seconds.
  explicit MotionPredictor(MotionModel model = MotionModel::Odometry, double max_gap = 1.0)
      : model_(model), max_gap_(max_gap) {}
  MotionModel model() const { return model_; }

  // Called for each scan, with the odometry pose of the base at the scan if
  // there is one. Returns the predicted base pose in the map frame.
  Pose2D predict(double stamp, const std::optional<Pose2D>& odom) const;
  // After the scan's pose was estimated.
  void update(double stamp, const Pose2D& estimate, const std::optional<Pose2D>& odom);
  // Commanded velocity (m/s, rad/s) in the base frame, for CmdVel.
  void setCommand(double v, double w) { cmd_v_ = v, cmd_w_ = w; }
  void reset();
  bool initialized() const { return has_last_; }
  // What it predicts from, for a state file (io/state_mapper.h).
  struct State {
    bool has_last = false;
    double last_stamp = 0.0;
    Pose2D last_estimate;
    std::optional<Pose2D> last_odom;
    Pose2D velocity;
    double cmd_v = 0.0, cmd_w = 0.0;
  };
  State state() const {
    return {has_last_, last_stamp_, last_estimate_, last_odom_, velocity_, cmd_v_, cmd_w_};
  }
  void restore(const State& s) {
    has_last_ = s.has_last, last_stamp_ = s.last_stamp, last_estimate_ = s.last_estimate;
    last_odom_ = s.last_odom, velocity_ = s.velocity, cmd_v_ = s.cmd_v, cmd_w_ = s.cmd_w;
  }

 private:
  MotionModel model_;
  double max_gap_;
  bool has_last_ = false;
  double last_stamp_ = 0.0;
  Pose2D last_estimate_;
  std::optional<Pose2D> last_odom_;
  // Per second, base frame (constant-velocity model), from the last interval
  // alone: an average over several lags sudden turns (Decisions:
  // constant-velocity model, in bench/RESULTS.md).
  Pose2D velocity_;
  double cmd_v_ = 0.0, cmd_w_ = 0.0;
};

}  // namespace fuzzy_slam
