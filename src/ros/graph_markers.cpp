#include "fuzzy_slam/ros/graph_markers.h"

namespace fuzzy_slam {
namespace ros_layer {

namespace {

visualization_msgs::Marker marker(const std::string& ns, int type, double width, float r, float g,
                                  float b, const std::string& frame, const ros::Time& stamp) {
  visualization_msgs::Marker m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.ns = ns;
  m.id = 0;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = width;
  m.color.r = r, m.color.g = g, m.color.b = b, m.color.a = 1.0f;
  return m;
}

geometry_msgs::Point point(const Pose2D& p) {
  geometry_msgs::Point q;
  q.x = p.x, q.y = p.y, q.z = 0.05;  // just above the map
  return q;
}

}  // namespace

visualization_msgs::MarkerArray toGraphMarkers(const Mapper& mapper, const std::string& frame,
                                               const ros::Time& stamp) {
  visualization_msgs::MarkerArray out;
  // Clear what an earlier (longer, or reset) graph left behind.
  visualization_msgs::Marker clear;
  clear.header.frame_id = frame;
  clear.header.stamp = stamp;
  clear.action = visualization_msgs::Marker::DELETEALL;
  out.markers.push_back(clear);
  const PoseGraph& g = mapper.submapGraph().poseGraph();
  if (g.nodes().empty()) return out;

  using visualization_msgs::Marker;
  Marker nodes = marker("nodes", Marker::SPHERE_LIST, 0.12, 0.1f, 0.4f, 0.9f, frame, stamp);
  for (const Pose2D& n : g.nodes()) nodes.points.push_back(point(n));
  Marker seq = marker("sequential_edges", Marker::LINE_LIST, 0.03, 0.1f, 0.4f, 0.9f, frame, stamp);
  Marker loops = marker("loop_edges", Marker::LINE_LIST, 0.06, 0.0f, 0.8f, 0.1f, frame, stamp);
  for (const PoseGraphEdge& e : g.edges()) {
    Marker& m = e.kind == EdgeKind::Loop ? loops : seq;
    m.points.push_back(point(g.nodes()[e.from]));
    m.points.push_back(point(g.nodes()[e.to]));
  }
  Marker rejected =
      marker("rejected_loops", Marker::LINE_LIST, 0.015, 0.9f, 0.2f, 0.2f, frame, stamp);
  const auto& submaps = mapper.submapGraph().submaps();
  for (const LoopCandidate& c : mapper.submapGraph().loopCandidates()) {
    if (c.accepted || c.query_submap >= submaps.size() || c.target_submap >= submaps.size())
      continue;
    rejected.points.push_back(point(g.nodes()[submaps[c.query_submap].node]));
    rejected.points.push_back(point(g.nodes()[submaps[c.target_submap].node]));
  }
  // rviz rejects an empty LINE_LIST with a warning: leave empty ones out.
  for (Marker* m : {&nodes, &seq, &loops, &rejected})
    if (!m->points.empty()) out.markers.push_back(*m);
  return out;
}

}  // namespace ros_layer
}  // namespace fuzzy_slam
