#!/usr/bin/python3
"""rostest checker: without odometry (odom_frame "") and with the commanded-velocity motion
model (the paper's "current moving command" on cmd_vel), the nodelet broadcasts map ->
base_link itself, and its poses follow the simulated robot's true motion. Only every 15th
sweep is published (0.67 Hz), so the robot moves up to ~0.6 m between scans: far more than
the wide search window of unmeasured motion (mapper/unmeasured_window_xy 0.25 m); with
motion_model none this test fails (about 2 m of drift), so the command must be used."""

import math
import os
import sys
import threading
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseWithCovarianceStamped

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import SimScanSource, wait_for  # noqa: E402


def relative(a, b):
    """Pose b in the frame of pose a (x, y, yaw)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = math.cos(a[2]), math.sin(a[2])
    dyaw = math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))
    return c * dx + s * dy, -s * dx + c * dy, dyaw


class NoOdometry(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_no_odometry")
        cls.lock = threading.Lock()
        cls.poses = []
        rospy.Subscriber("/pose", PoseWithCovarianceStamped, cls._pose_cb, queue_size=100)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.source = SimScanSource(publish_odom=False, publish_cmd_vel=True, scan_every=15)

    @classmethod
    def tearDownClass(cls):
        cls.source.stop()

    @classmethod
    def _pose_cb(cls, msg):
        q = msg.pose.pose.orientation
        with cls.lock:
            cls.poses.append((msg.header.stamp.to_nsec(), (msg.pose.pose.position.x,
                              msg.pose.pose.position.y, 2 * math.atan2(q.z, q.w))))

    def test_1_map_to_base_link_on_tf(self):
        t = self.tf_buffer.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(30))
        self.assertEqual(t.child_frame_id, "base_link")
        self.assertFalse(self.tf_buffer.can_transform("map", "odom", rospy.Time(0)),
                         "an odom frame appeared although there is no odometry")

    def test_2_poses_follow_the_true_motion(self):
        truth = self.source.truth

        def travelled():
            with self.lock:
                if len(self.poses) < 2:
                    return 0.0
                first, last = self.poses[0][0], self.poses[-1][0]
            return math.hypot(*relative(truth[first], truth[last])[:2])
        wait_for(lambda: travelled() > 3.0, 120, "the robot to drive 3 m")
        with self.lock:
            poses = list(self.poses)
        t0, p0 = poses[0]
        worst = 0.0
        for t, p in poses[1:]:
            est = relative(p0, p)
            true = relative(truth[t0], truth[t])
            worst = max(worst, math.hypot(est[0] - true[0], est[1] - true[1]))
        print("no odometry, cmd_vel model: %d poses, worst drift %.3f m over %.1f m"
              % (len(poses), worst, travelled()))
        self.assertLess(worst, 0.3)


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_no_odometry", NoOdometry, sys.argv)
