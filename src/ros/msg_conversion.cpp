#include "fuzzy_slam/ros/msg_conversion.h"

#include <tf2/LinearMath/Matrix3x3.h>
#include <tf2/LinearMath/Quaternion.h>

#include <algorithm>
#include <cmath>

namespace fuzzy_slam {
namespace ros_layer {

int8_t fuzzyCell(float confidence, bool known) {
  if (!known || !std::isfinite(confidence)) return kUnknownCell;
  const double c = std::min(1.0, std::max(0.0, static_cast<double>(confidence)));
  return static_cast<int8_t>(std::lround(100.0 * c));
}

nav_msgs::MapMetaData mapMetaData(int width, int height, double resolution, double origin_x,
                                  double origin_y, const ros::Time& stamp) {
  nav_msgs::MapMetaData m;
  m.map_load_time = stamp;
  m.resolution = static_cast<float>(resolution);
  m.width = static_cast<uint32_t>(width);
  m.height = static_cast<uint32_t>(height);
  m.origin.position.x = origin_x;
  m.origin.position.y = origin_y;
  m.origin.orientation.w = 1.0;
  return m;
}

nav_msgs::OccupancyGrid toOccupancyGrid(const io::OccupancyRaster& r, const std::string& frame,
                                        const ros::Time& stamp) {
  nav_msgs::OccupancyGrid msg;
  msg.header.frame_id = frame;
  msg.header.stamp = stamp;
  msg.info = mapMetaData(r.width, r.height, r.resolution, r.origin_x, r.origin_y, stamp);
  msg.data = r.data;  // same layout: row-major, row 0 = lowest y
  return msg;
}

nav_msgs::OccupancyGrid toOccupancyGrid(const Mapper& mapper, const std::string& frame,
                                        const ros::Time& stamp, int step) {
  return toOccupancyGrid(io::occupancyFrom(mapper, step), frame, stamp);
}

nav_msgs::OccupancyGrid toFuzzyLayerGrid(const FuzzyGrid& grid, Layer layer,
                                         const std::string& frame, const ros::Time& stamp) {
  nav_msgs::OccupancyGrid msg;
  msg.header.frame_id = frame;
  msg.header.stamp = stamp;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  grid.bounds(x0, y0, x1, y1);
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  const double res = grid.resolution();
  msg.info = mapMetaData(w, h, res, x0 * res, y0 * res, stamp);
  // Cell by cell from the tiles: no dense float copy of the layer.
  msg.data.assign(static_cast<size_t>(w) * h, kUnknownCell);
  grid.forEachCell(layer, [&](int ix, int iy, float v, bool known) {
    const int cx = ix - x0, cy = iy - y0;
    if (known && cx >= 0 && cy >= 0 && cx < w && cy < h)
      msg.data[static_cast<size_t>(cy) * w + cx] = fuzzyCell(v, true);
  });
  return msg;
}

geometry_msgs::Pose toPoseMsg(const Pose2D& p) {
  geometry_msgs::Pose m;
  m.position.x = p.x;
  m.position.y = p.y;
  m.orientation.z = std::sin(0.5 * p.theta);
  m.orientation.w = std::cos(0.5 * p.theta);
  return m;
}

geometry_msgs::Transform toTransformMsg(const Pose2D& p) {
  geometry_msgs::Transform t;
  t.translation.x = p.x;
  t.translation.y = p.y;
  t.rotation = toPoseMsg(p).orientation;
  return t;
}

geometry_msgs::TransformStamped toTransformStamped(const Pose2D& p, const std::string& parent,
                                                   const std::string& child,
                                                   const ros::Time& stamp) {
  geometry_msgs::TransformStamped t;
  t.header.frame_id = parent;
  t.header.stamp = stamp;
  t.child_frame_id = child;
  t.transform = toTransformMsg(p);
  return t;
}

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

LaserMount laserMountFrom(const geometry_msgs::Transform& t) {
  const auto& q = t.rotation;
  tf2::Matrix3x3 r(tf2::Quaternion(q.x, q.y, q.z, q.w));
  LaserMount m;
  m.upside_down = r[2][2] < 0.0;
  // The laser's x axis projected on the plane gives the yaw in either case.
  m.pose = Pose2D(t.translation.x, t.translation.y, std::atan2(r[1][0], r[0][0]));
  return m;
}

Pose2D fromTransformMsg(const geometry_msgs::Transform& t) {
  return Pose2D(t.translation.x, t.translation.y, yawOf(t.rotation));
}

geometry_msgs::PoseWithCovarianceStamped toPoseWithCovariance(const Pose2D& p,
                                                              const double cov3x3[9],
                                                              const std::string& frame,
                                                              const ros::Time& stamp) {
  geometry_msgs::PoseWithCovarianceStamped m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.pose.pose = toPoseMsg(p);
  // 3x3 index (x=0, y=1, theta=2) -> 6x6 index (x=0, y=1, yaw=5).
  static const int kIndex[3] = {0, 1, 5};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.pose.covariance[kIndex[r] * 6 + kIndex[c]] = cov3x3[r * 3 + c];
  for (int k = 2; k <= 4; ++k) m.pose.covariance[k * 6 + k] = 1e-9;
  return m;
}

nav_msgs::Path toPath(const std::vector<TrajectoryEntry>& trajectory, const std::string& frame,
                      const ros::Time& stamp) {
  nav_msgs::Path path;
  path.header.frame_id = frame;
  path.header.stamp = stamp;
  path.poses.reserve(trajectory.size());
  for (const auto& e : trajectory) {
    geometry_msgs::PoseStamped ps;
    ps.header.frame_id = frame;
    ps.header.stamp.fromSec(std::max(0.0, e.stamp));
    ps.pose = toPoseMsg(e.base_pose);
    path.poses.push_back(ps);
  }
  return path;
}

}  // namespace ros_layer
}  // namespace fuzzy_slam
