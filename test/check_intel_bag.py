#!/usr/bin/python3
"""rostest checker: the Intel Research Lab log (../shared/datasets/intel.raw.log.gz) turned
into a real rosbag by log_to_rosbag, played with /clock into the nodelet: the nodelet picks
the SICK LMS profile from the scans (no profile given), every scan is placed, map -> odom is
on tf, and the final pose is close to the data set's reference (intel.gt.tum), far closer
than the odometry's (intel.odom.tum). Skips when the data set is absent."""

import math
import os
import shutil
import sys
import tempfile
import threading
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseWithCovarianceStamped
from rosgraph_msgs.msg import Log

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import (datasets_dir, log_to_bag, play_bag, relative,  # noqa: E402
                                wait_for_poses_to_settle, yaw_of)

LOG = os.path.join(datasets_dir(), "intel.raw.log.gz")
GT = os.path.join(datasets_dir(), "intel.gt.tum")
ODOM = os.path.join(datasets_dir(), "intel.odom.tum")
RATE = float(os.environ.get("FUZZY_SLAM_BAG_RATE", "25"))


def read_tum(path):
    poses = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            t, x, y, _, _, _, qz, qw = map(float, line.split()[:8])
            poses.append((t, x, y, 2.0 * math.atan2(qz, qw)))
    return poses


class IntelBag(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(LOG):
            self.skipTest("data set absent: %s (set FUZZY_SLAM_DATASETS)" % LOG)
        rospy.init_node("check_intel_bag")
        self.tmp = tempfile.mkdtemp(prefix="fuzzy_slam_intel_")
        self.lock = threading.Lock()
        self.poses = []
        rospy.Subscriber("/pose", PoseWithCovarianceStamped, self._pose_cb, queue_size=2000)
        self.log = []
        rospy.Subscriber("/rosout", Log, lambda m: self.log.append(m.msg), queue_size=1000)
        self.tf_buffer = tf2_ros.Buffer(rospy.Duration(3000))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)

    def tearDown(self):
        shutil.rmtree(getattr(self, "tmp", ""), ignore_errors=True)

    def _pose_cb(self, msg):
        with self.lock:
            self.poses.append(msg)

    def test_final_pose_close_to_reference(self):
        bag = os.path.join(self.tmp, "intel.bag")
        conv = log_to_bag(LOG, bag)
        self.assertEqual(conv.returncode, 0, conv.stdout)
        self.assertIn("wrote 910 scans", conv.stdout)
        rospy.wait_for_service("/fuzzy_slam/pause", timeout=60)
        play = play_bag(bag, RATE)
        self.assertEqual(play.returncode, 0, play.stdout)

        gt, odom = read_tum(GT), read_tum(ODOM)
        # Wait (wall time) for the nodelet to work through the bag.
        wait_for_poses_to_settle(self.lock, self.poses, gt[-10][0], 400)
        with self.lock:
            poses = list(self.poses)
        self.assertGreaterEqual(len(poses), 900, "scans placed: %d of 910" % len(poses))
        # The map frame starts at the first scan's base pose, the reference at its own
        # first pose: compare the final pose relative to the first in both (in this log
        # the laser is at the robot origin, so base and laser poses agree).
        def pose_of(msg):
            p = msg.pose.pose
            return (p.position.x, p.position.y, yaw_of(p.orientation))

        by_stamp = {round(g[0], 4): g for g in gt}
        first_gt = by_stamp[round(poses[0].header.stamp.to_sec(), 4)]
        last_gt = by_stamp[round(poses[-1].header.stamp.to_sec(), 4)]
        est = relative(pose_of(poses[0]), pose_of(poses[-1]))
        ref = relative(first_gt[1:4], last_gt[1:4])
        odom_by_stamp = {round(o[0], 4): o for o in odom}
        odo = relative(odom_by_stamp[round(first_gt[0], 4)][1:4], odom_by_stamp[round(last_gt[0], 4)][1:4])
        err = math.hypot(est[0] - ref[0], est[1] - ref[1])
        yaw_err = abs(math.atan2(math.sin(est[2] - ref[2]), math.cos(est[2] - ref[2])))
        odom_err = math.hypot(odo[0] - ref[0], odo[1] - ref[1])
        print("intel bag: %d poses, final error %.3f m / %.3f rad (odometry: %.3f m)"
              % (len(poses), err, yaw_err, odom_err))
        # The offline runner on the same log ends 0.05 m / 0.004 rad from the reference.
        self.assertLess(err, 0.3, "final position error %.2f m" % err)
        self.assertLess(err, 0.1 * odom_err)
        self.assertLess(yaw_err, 0.05)
        # The profile came from the scans: 180 beams 1 deg apart, a SICK LMS.
        picked = [m for m in self.log if "sensor profile" in m]
        self.assertTrue(any(m.startswith("fuzzy_slam: sensor profile sick_lms (picked from the "
                                         "scans: 180 beams 1 deg apart") for m in picked), picked)
        # map -> odom was broadcast during the run.
        self.tf_buffer.lookup_transform("map", "odom", rospy.Time(0), rospy.Duration(5))


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_intel_bag", IntelBag, sys.argv)
