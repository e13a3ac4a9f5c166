// Pure conversions between the core's types and ROS messages: no node
// handles, no tf, no clocks (stamps and frames are arguments), so each one is
// unit-tested on its own (test/test_msg_conversion.cpp).
#pragma once

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/Transform.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>

#include <cstdint>
#include <string>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/io/occupancy_raster.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {
namespace ros_layer {

// One cell of a fuzzy layer, confidence 0..1 -> 0..100 (rounded); -1 unseen.
int8_t fuzzyCell(float confidence, bool known);

// Metadata and geometry of a grid message: the window covers the cells seen
// so far; origin = lower-left corner of its cell (0, 0).
nav_msgs::MapMetaData mapMetaData(int width, int height, double resolution, double origin_x,
                                  double origin_y, const ros::Time& stamp);

// The ternary map (map_server / amcl / move_base convention): the io layer's
// raster under the mapper's occupancy rule (the one the saved PGM and the
// offline runner's map.pgm use), as a message.
nav_msgs::OccupancyGrid toOccupancyGrid(const io::OccupancyRaster& raster, const std::string& frame,
                                        const ros::Time& stamp);
// `step` as io::occupancyFrom (coarser cells for a large map).
nav_msgs::OccupancyGrid toOccupancyGrid(const Mapper& mapper, const std::string& frame,
                                        const ros::Time& stamp, int step = 1);
// A fuzzy layer (occupied, space or the combined eq. 7) scaled to 0..100.
nav_msgs::OccupancyGrid toFuzzyLayerGrid(const FuzzyGrid& grid, Layer layer,
                                         const std::string& frame, const ros::Time& stamp);

geometry_msgs::Pose toPoseMsg(const Pose2D& p);
geometry_msgs::Transform toTransformMsg(const Pose2D& p);
geometry_msgs::TransformStamped toTransformStamped(const Pose2D& p, const std::string& parent,
                                                   const std::string& child,
                                                   const ros::Time& stamp);
// Where a laser sits on the base, projected on the plane. `upside_down` is
// set when the laser's z axis points down: its beam angles then run
// clockwise in the base frame and the scan must be mirrored (see
// sensor_bridge's mirrored()).
struct LaserMount {
  Pose2D pose;
  bool upside_down = false;
};
LaserMount laserMountFrom(const geometry_msgs::Transform& base_to_laser);

// Planar part of a 3D transform: x, y and the yaw.
Pose2D fromTransformMsg(const geometry_msgs::Transform& t);
double yawOf(const geometry_msgs::Quaternion& q);

// The pose with the registration's 3x3 (x, y, theta) covariance placed in the
// 6x6 (x, y, z, roll, pitch, yaw) matrix; z, roll and pitch get a tiny
// variance (the robot is planar) so consumers that invert it do not fail.
geometry_msgs::PoseWithCovarianceStamped toPoseWithCovariance(const Pose2D& p,
                                                              const double cov3x3[9],
                                                              const std::string& frame,
                                                              const ros::Time& stamp);

nav_msgs::Path toPath(const std::vector<TrajectoryEntry>& trajectory, const std::string& frame,
                      const ros::Time& stamp);

}  // namespace ros_layer
}  // namespace fuzzy_slam
