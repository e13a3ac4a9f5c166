#include "fuzzy_slam/motion_prediction.h"

#include <algorithm>

#include <stdexcept>

namespace fuzzy_slam {

namespace {
struct NamedModel {
  const char* name;
  MotionModel model;
};
constexpr NamedModel kModels[] = {{"odometry", MotionModel::Odometry},
                                  {"cmd_vel", MotionModel::CmdVel},
                                  {"constant_velocity", MotionModel::ConstantVelocity},
                                  {"none", MotionModel::None}};
}  // namespace

MotionModel motionModelFromString(const std::string& name) {
  for (const auto& m : kModels)
    if (name == m.name) return m.model;
  std::string known;
  for (const auto& m : kModels) known += (known.empty() ? "" : ", ") + std::string(m.name);
  throw std::invalid_argument("unknown motion model '" + name + "' (known: " + known + ")");
}

std::string toString(MotionModel m) {
  for (const auto& k : kModels)
    if (k.model == m) return k.name;
  return "?";
}

std::vector<std::string> motionModelNames() {
  std::vector<std::string> names;
  for (const auto& m : kModels) names.push_back(m.name);
  return names;
}

Pose2D MotionPredictor::predict(double stamp, const std::optional<Pose2D>& odom) const {
  if (!has_last_) return Pose2D();
  const double dt = std::clamp(stamp - last_stamp_, 0.0, max_gap_);
  switch (model_) {
    case MotionModel::Odometry:
      if (odom && last_odom_) return last_estimate_.compose(last_odom_->between(*odom));
      [[fallthrough]];  // no odometry for this scan: keep moving as before
    case MotionModel::ConstantVelocity:
      return last_estimate_.compose(
          Pose2D(velocity_.x * dt, velocity_.y * dt, velocity_.theta * dt));
    case MotionModel::CmdVel:
      return last_estimate_.compose(Pose2D(cmd_v_ * dt, 0.0, cmd_w_ * dt));
    case MotionModel::None:
      return last_estimate_;
  }
  return last_estimate_;
}

void MotionPredictor::update(double stamp, const Pose2D& estimate,
                             const std::optional<Pose2D>& odom) {
  if (has_last_) {
    const double dt = stamp - last_stamp_;
    if (dt > 1e-6) {
      const Pose2D d = last_estimate_.between(estimate);
      velocity_ = Pose2D(d.x / dt, d.y / dt, 0.0);
      velocity_.theta = d.theta / dt;  // not normalized: a rate
    }
  }
  has_last_ = true;
  last_stamp_ = stamp;
  last_estimate_ = estimate;
  if (odom) last_odom_ = odom;
}

void MotionPredictor::reset() {
  has_last_ = false;
  last_odom_.reset();
  velocity_ = Pose2D();
}

}  // namespace fuzzy_slam
