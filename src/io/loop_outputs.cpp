#include "fuzzy_slam/io/loop_outputs.h"

#include "fuzzy_slam/io/layer_images.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace fuzzy_slam {
namespace io {

void writeLoopsCsv(const std::string& path, const Mapper& mapper) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write");
  f << "stamp,query_submap,target_submap,accepted,score,overlap,second_score,"
       "predicted_x,predicted_y,predicted_theta,found_x,found_y,found_theta,correction_m,"
       "query_anchor_stamp,target_anchor_stamp,edge_x,edge_y,edge_theta,window_xy,window_theta,"
       "evaluations,reason\n";
  char buf[512];
  for (const LoopCandidate& c : mapper.submapGraph().loopCandidates()) {
    const LoopMatch& m = c.match;
    std::snprintf(
        buf, sizeof buf, "%.6f,%zu,%zu,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,%.4f,",
        c.stamp, c.query_submap, c.target_submap, c.accepted ? 1 : 0, m.score, m.overlap,
        m.second_score, c.predicted.x, c.predicted.y, c.predicted.theta, m.pose.x, m.pose.y,
        m.pose.theta, std::hypot(m.pose.x - c.predicted.x, m.pose.y - c.predicted.y));
    f << buf;
    std::snprintf(buf, sizeof buf, "%.6f,%.6f,%.4f,%.4f,%.5f,%.3f,%.5f,%d,", c.query_anchor_stamp,
                  c.target_anchor_stamp, c.edge.x, c.edge.y, c.edge.theta, m.window.xy,
                  m.window.theta, m.evaluations);
    std::string reason = c.reason;
    for (char& ch : reason)
      if (ch == ',' || ch == '\n') ch = ';';
    f << buf << reason << "\n";
  }
  if (!f) throw std::runtime_error(path + ": write failed");
}

void writeSubmapsCsv(const std::string& path, const Mapper& mapper) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write");
  f << "submap,first_stamp,last_stamp,scans\n";
  // A submap holds the trajectory's scans from its first one up to the next
  // submap's first.
  const auto& traj = mapper.trajectory();
  const auto& subs = mapper.submapGraph().submaps();
  char buf[128];
  for (size_t k = 0; k < subs.size(); ++k) {
    const size_t first = subs[k].first_scan;
    const size_t end = k + 1 < subs.size() ? subs[k + 1].first_scan : traj.size();
    if (first >= end || end > traj.size()) continue;
    std::snprintf(buf, sizeof buf, "%zu,%.6f,%.6f,%zu\n", k, traj[first].stamp, traj[end - 1].stamp,
                  end - first);
    f << buf;
  }
  if (!f) throw std::runtime_error(path + ": write failed");
}

LoopDrawing loopDrawing(const Mapper& mapper) {
  LoopDrawing d;
  d.path.reserve(mapper.trajectory().size());
  for (const TrajectoryEntry& t : mapper.trajectory()) d.path.push_back(t.base_pose);
  const SubmapGraph& graph = mapper.submapGraph();
  const auto& submaps = graph.submaps();
  for (const LoopCandidate& c : graph.loopCandidates())
    if (!c.accepted && c.query_submap < submaps.size() && c.target_submap < submaps.size())
      d.rejected.emplace_back(submaps[c.query_submap].node, submaps[c.target_submap].node);
  d.nodes = graph.poseGraph().nodes();
  d.edges = graph.poseGraph().edges();
  return d;
}

void writeLoopsPng(const std::string& path, const FuzzyGrid& map, const LoopDrawing& drawing) {
  // The occupied layer, dark on white.
  int ix0, iy0;
  cv::Mat img = layerImage(map, Layer::Occupied, ix0, iy0, {true, true});
  const double res = map.resolution();
  auto px = [&](const Pose2D& p) {
    return cv::Point(static_cast<int>(std::lround(p.x / res - 0.5 - ix0)),
                     img.rows - 1 - static_cast<int>(std::lround(p.y / res - 0.5 - iy0)));
  };
  const std::vector<Pose2D>& path_poses = drawing.path;
  for (size_t i = 1; i < path_poses.size(); ++i)
    cv::line(img, px(path_poses[i - 1]), px(path_poses[i]), cv::Scalar(170, 170, 170), 1,
             cv::LINE_AA);
  const std::vector<Pose2D>& nodes = drawing.nodes;
  for (const auto& [from, to] : drawing.rejected)
    cv::line(img, px(nodes[from]), px(nodes[to]), cv::Scalar(80, 80, 255), 1, cv::LINE_AA);
  for (const PoseGraphEdge& e : drawing.edges)
    cv::line(img, px(nodes[e.from]), px(nodes[e.to]),
             e.kind == EdgeKind::Loop ? cv::Scalar(0, 170, 0) : cv::Scalar(200, 120, 0),
             e.kind == EdgeKind::Loop ? 2 : 1, cv::LINE_AA);
  for (const Pose2D& n : nodes) cv::circle(img, px(n), 2, cv::Scalar(200, 120, 0), cv::FILLED);
  writeImage(path, img);
}

}  // namespace io
}  // namespace fuzzy_slam
