// toGraphMarkers: the pose graph of a mapper that closed a loop, as markers.
#include <gtest/gtest.h>

#include "fuzzy_slam/ros/graph_markers.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {
const visualization_msgs::Marker* find(const visualization_msgs::MarkerArray& a,
                                       const std::string& ns) {
  for (const auto& m : a.markers)
    if (m.ns == ns) return &m;
  return nullptr;
}
}  // namespace

TEST(GraphMarkers, EmptyGraphOnlyClears) {
  const Mapper m;
  const auto a = ros_layer::toGraphMarkers(m, "map", ros::Time(5.0));
  ASSERT_EQ(a.markers.size(), 1u);
  EXPECT_EQ(a.markers[0].action, visualization_msgs::Marker::DELETEALL);
}

TEST(GraphMarkers, NodesAndEdgesOfARoundTrip) {
  // Round the office twice: submaps every 1 m, loops to the first round.
  MapperOptions o;
  o.loop_closure.enabled = true;
  o.loop_closure.submap_distance = 1.0;
  o.loop_closure.min_path_separation = 3.0;
  Mapper m(o);
  const World w = officeWorld();
  Pose2D p(-1.5, -0.5, 0.0);
  std::vector<Pose2D> route{p};
  for (int lap = 0; lap < 2; ++lap)
    for (int side = 0; side < 4; ++side) {
      const int steps = side % 2 == 0 ? 30 : 10;
      for (int i = 0; i < steps; ++i) route.push_back(route.back().compose({0.1, 0, 0}));
      for (int i = 0; i < 9; ++i) route.push_back(route.back().compose({0, 0, 10.0 * M_PI / 180}));
    }
  Pose2D odom;
  for (size_t i = 0; i < route.size(); ++i) {
    if (i > 0) odom = odom.compose(route[i - 1].between(route[i]));
    m.addScan(makeScan(w, route[i], LaserSpec(), 0.005, static_cast<uint32_t>(i), 0.1 * i), odom);
  }
  ASSERT_GT(m.submapGraph().poseGraph().nodes().size(), 3u);
  const auto a = ros_layer::toGraphMarkers(m, "map", ros::Time(5.0));
  const auto* nodes = find(a, "nodes");
  const auto* seq = find(a, "sequential_edges");
  ASSERT_TRUE(nodes && seq);
  EXPECT_EQ(nodes->points.size(), m.submapGraph().poseGraph().nodes().size());
  EXPECT_EQ(nodes->header.frame_id, "map");
  EXPECT_EQ(seq->points.size(), 2 * (m.submapGraph().poseGraph().edges().size() -
                                     m.submapGraph().poseGraph().loopEdgeCount()));
  // Node markers sit at the node poses.
  EXPECT_NEAR(nodes->points.back().x, m.submapGraph().poseGraph().nodes().back().x, 1e-9);
  EXPECT_NEAR(nodes->points.back().y, m.submapGraph().poseGraph().nodes().back().y, 1e-9);
  ASSERT_GT(m.submapGraph().poseGraph().loopEdgeCount(), 0u);
  const auto* loops = find(a, "loop_edges");
  ASSERT_TRUE(loops);
  EXPECT_EQ(loops->points.size(), 2 * m.submapGraph().poseGraph().loopEdgeCount());
}
