#!/usr/bin/python3
"""rostest checker: the Intel lab log as a real rosbag (log_to_rosbag), played with /clock into
the nodelet with loop_closure/enabled: the pose graph arrives on /pose_graph as a MarkerArray
with nodes, sequential edges and loop edges (each loop edge joining two node markers), every
scan is placed and the final pose is close to the reference. Skips without the data set."""

import math
import os
import shutil
import sys
import tempfile
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseWithCovarianceStamped
from visualization_msgs.msg import Marker, MarkerArray

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import (datasets_dir, log_to_bag, play_bag, relative,  # noqa: E402
                                wait_for, wait_for_poses_to_settle, yaw_of)
from check_intel_bag import read_tum  # noqa: E402

LOG = os.path.join(datasets_dir(), "intel.raw.log.gz")
GT = os.path.join(datasets_dir(), "intel.gt.tum")
RATE = float(os.environ.get("FUZZY_SLAM_BAG_RATE", "25"))


class LoopClosureBag(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(LOG):
            self.skipTest("data set absent: %s (set FUZZY_SLAM_DATASETS)" % LOG)
        rospy.init_node("check_loop_closure_bag")
        self.tmp = tempfile.mkdtemp(prefix="fuzzy_slam_loops_")
        self.lock = threading.Lock()
        self.poses, self.graphs = [], []
        rospy.Subscriber("/pose", PoseWithCovarianceStamped, self._pose_cb, queue_size=2000)
        rospy.Subscriber("/pose_graph", MarkerArray, self._graph_cb, queue_size=100)

    def tearDown(self):
        shutil.rmtree(getattr(self, "tmp", ""), ignore_errors=True)

    def _pose_cb(self, msg):
        with self.lock:
            self.poses.append(msg)

    def _graph_cb(self, msg):
        with self.lock:
            self.graphs.append(msg)

    def test_pose_graph_with_loops(self):
        bag = os.path.join(self.tmp, "intel.bag")
        conv = log_to_bag(LOG, bag)
        self.assertEqual(conv.returncode, 0, conv.stdout)
        rospy.wait_for_service("/fuzzy_slam/pause", timeout=60)
        play = play_bag(bag, RATE)
        self.assertEqual(play.returncode, 0, play.stdout)
        gt = read_tum(GT)
        wait_for_poses_to_settle(self.lock, self.poses, gt[-10][0], 400)
        # The graph goes out with the maps (map_update_interval) once it has changed.
        wait_for(lambda: self.graphs and any(m.ns == "loop_edges" for m in self.graphs[-1].markers),
                 60, "a pose graph with loop edges on /pose_graph")
        with self.lock:
            graph = self.graphs[-1]
            poses = list(self.poses)
        by_ns = {m.ns: m for m in graph.markers if m.action == Marker.ADD}
        self.assertIn("nodes", by_ns)
        self.assertIn("sequential_edges", by_ns)
        self.assertIn("loop_edges", by_ns, "no loop closed on intel")
        nodes = {(round(p.x, 6), round(p.y, 6)) for p in by_ns["nodes"].points}
        self.assertGreater(len(nodes), 50)
        loops = by_ns["loop_edges"].points
        self.assertGreater(len(loops), 20)
        self.assertEqual(len(loops) % 2, 0)
        for p in loops:  # loop edges join graph nodes
            self.assertIn((round(p.x, 6), round(p.y, 6)), nodes)
        self.assertEqual(by_ns["nodes"].header.frame_id, "map")
        self.assertGreaterEqual(len(poses), 900)
        # The map frame starts at the first scan, the reference at its own first pose:
        # compare the last pose relative to the first one in both.
        by_stamp = {round(g[0], 4): g for g in gt}
        first_gt = by_stamp[round(poses[0].header.stamp.to_sec(), 4)]
        last_gt = by_stamp[round(poses[-1].header.stamp.to_sec(), 4)]

        def pose_of(msg):
            q = msg.pose.pose
            return (q.position.x, q.position.y, yaw_of(q.orientation))

        est = relative(pose_of(poses[0]), pose_of(poses[-1]))
        ref = relative(first_gt[1:4], last_gt[1:4])
        err = math.hypot(est[0] - ref[0], est[1] - ref[1])
        print("loop closure bag: %d graph messages, %d nodes, %d loop edges, final error %.3f m"
              % (len(self.graphs), len(nodes), len(loops) // 2, err))
        self.assertLess(err, 0.3)


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_loop_closure_bag", LoopClosureBag, sys.argv)
