#!/usr/bin/python3
"""rostest check for sim_node.test: what the simulated robot publishes and writes."""

import math
import os
import sys
import time
import unittest

import rospy
import rostest
import tf2_ros
from nav_msgs.msg import Odometry

from fuzzy_slam.srv import Teleport

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from fuzzy_slam_sim.tum import read_tum  # noqa: E402


def yaw_of(q):
    return 2 * math.atan2(q.z, q.w)


class SimNodeTest(unittest.TestCase):
    def test_odometry_truth_tf_and_truth_file(self):
        odom, truth = [], []
        rospy.Subscriber("odom", Odometry, odom.append, queue_size=1000)
        rospy.Subscriber("ground_truth", Odometry, truth.append, queue_size=1000)
        buf = tf2_ros.Buffer()
        tf2_ros.TransformListener(buf)
        # The route starts after 1.5 simulated s standing still; at speedup 4 the robot has
        # driven a few metres along the south corridor (+x) after 8 s.
        deadline = time.time() + 60
        while time.time() < deadline and (len(truth) < 2 or truth[-1].pose.pose.position.x < 2.0):
            time.sleep(0.1)
        self.assertGreater(len(truth), 100)
        first, last = truth[0].pose.pose, truth[-1].pose.pose
        self.assertEqual(truth[0].header.frame_id, "world")
        self.assertEqual(truth[0].child_frame_id, "base_link")
        # The first message heard may come after the start (the subscriber connects while the
        # robot drives on; the truth file below holds the start): somewhere on the first leg.
        self.assertGreaterEqual(first.position.x, -1e-6)
        self.assertLess(first.position.x, last.position.x)
        self.assertAlmostEqual(first.position.y, 0.0, places=6)
        self.assertGreater(last.position.x, 2.0)
        self.assertAlmostEqual(last.position.y, 0.0, places=6)  # a straight leg along y = 0
        self.assertAlmostEqual(yaw_of(last.orientation), 0.0, places=6)

        self.assertEqual(odom[0].header.frame_id, "odom")
        self.assertEqual(odom[0].child_frame_id, "base_link")
        # Odometry and truth of the same tick share a stamp (truth may arrive a bit later).
        truth_at = {m.header.stamp: m.pose.pose for m in list(truth)}
        last_odom = next(m for m in reversed(list(odom)) if m.header.stamp in truth_at)
        o, t = last_odom.pose.pose.position, truth_at[last_odom.header.stamp]
        drift = math.hypot(o.x - t.position.x, o.y - t.position.y)
        self.assertGreater(drift, 1e-4)  # wheel odometry is noisy...
        self.assertLess(drift, 0.2)  # ...but close to the truth after a few metres
        stamps = [m.header.stamp.to_sec() for m in odom]
        self.assertTrue(all(b > a for a, b in zip(stamps, stamps[1:])))
        self.assertLess(abs(stamps[-1] - time.time()), 5.0)  # wall time, not /clock

        # tf carries the same odometry, and the laser mount.
        tr = buf.lookup_transform("odom", "base_link", last_odom.header.stamp,
                                  rospy.Duration(2.0)).transform.translation
        self.assertAlmostEqual(tr.x, o.x, places=6)
        mount = buf.lookup_transform("base_link", "laser", rospy.Time(0), rospy.Duration(2.0))
        self.assertAlmostEqual(mount.transform.translation.x, 0.145, places=6)

        # The truth file holds the laser poses (base (+) mount) of the sweeps, in wall time.
        path = rospy.get_param("~truth_tum")
        rows = read_tum(path)
        os.unlink(path)
        self.assertGreater(len(rows), 20)
        self.assertAlmostEqual(rows[0][1], 0.145, places=5)
        self.assertTrue(all(b[0] > a[0] for a, b in zip(rows, rows[1:])))
        self.assertLess(abs(rows[-1][0] - time.time()), 5.0)

    def test_teleport_moves_the_truth_and_not_the_odometry(self):
        odom, truth = [], []
        rospy.Subscriber("odom", Odometry, odom.append, queue_size=1000)
        rospy.Subscriber("ground_truth", Odometry, truth.append, queue_size=1000)
        rospy.wait_for_service("fuzzy_slam_sim/teleport", timeout=30)
        deadline = time.time() + 30
        while time.time() < deadline and (len(truth) < 10 or len(odom) < 10):
            time.sleep(0.05)
        r = rospy.ServiceProxy("fuzzy_slam_sim/teleport", Teleport)(-2.0, 4.5)
        self.assertTrue(r.success, r.message)
        # Set down on the west leg (x = -2), driven southwards.
        self.assertAlmostEqual(r.pose.x, -2.0, places=6)
        self.assertAlmostEqual(r.pose.y, 4.5, delta=0.011)
        self.assertAlmostEqual(r.pose.theta, -math.pi / 2, places=6)
        jump = rospy.Time.now()
        time.sleep(1.0)
        later = [m for m in list(truth) if m.header.stamp > jump]
        self.assertTrue(later)
        self.assertAlmostEqual(later[0].pose.pose.position.x, -2.0, places=6)
        self.assertLess(abs(later[0].pose.pose.position.y - 4.5), 0.5)
        # The odometry goes on from where it was: no step bigger than a tick's motion.
        steps = [math.hypot(b.pose.pose.position.x - a.pose.pose.position.x,
                            b.pose.pose.position.y - a.pose.pose.position.y)
                 for a, b in zip(odom, odom[1:])]
        self.assertLess(max(steps), 0.05)


if __name__ == "__main__":
    rospy.init_node("check_sim_node")
    rostest.rosrun("fuzzy_slam", "sim_node", SimNodeTest)
