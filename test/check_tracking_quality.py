#!/usr/bin/python3
"""rostest checker, issue 18 item 6: the nodelet's tracking-quality self-check on /diagnostics.
While the simulated corridor robot's scans register, the `tracking quality` task is OK
(verdict good). Then the robot stands still and sees only clutter (random short ranges, no
wall where the map has them): registrations fail or score low, the task goes ERROR (verdict
failing) with the shares in its key/values, and a ROS warning says so once it worsens."""

import os
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import LaserScan

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import Diagnostics, SimScanSource, wait_for  # noqa: E402

QUALITY = "tracking quality"


class TrackingQualityOnDiagnostics(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_tracking_quality")
        cls.diag = Diagnostics()
        cls.lock = threading.Lock()
        cls.warnings = []
        rospy.Subscriber("/rosout", Log, cls._log_cb, queue_size=200)
        rospy.wait_for_service("/dynamic_map", timeout=60)
        cls.inject = rospy.Publisher("/scan", LaserScan, queue_size=50)
        cls.source = SimScanSource(speedup=1.0)

    @classmethod
    def tearDownClass(cls):
        cls.source.stop()

    @classmethod
    def _log_cb(cls, msg):
        if msg.level == Log.WARN and "tracking quality" in msg.msg:
            with cls.lock:
                cls.warnings.append(msg.msg)

    def status(self):
        with self.diag.lock:
            return self.diag.status.get(QUALITY)

    def wait_level(self, level, timeout=60):
        return wait_for(lambda: (self.status() or (None,))[0] == level and self.status(), timeout,
                        "diagnostics '%s' at level %d" % (QUALITY, level))

    def test_good_tracking_is_ok_and_clutter_makes_it_an_error(self):
        # Judged once quality/min_registrations registrations are in.
        self.diag.wait_number(QUALITY, "registrations judged", lambda v: v >= 20, timeout=90)
        level, message, values = self.status()
        self.assertEqual(level, DiagnosticStatus.OK, message)
        self.assertEqual(values["verdict"], "good")
        self.assertLess(float(values["failed share"]), 0.1)
        with self.lock:
            self.assertEqual(self.warnings, [])

        self.source.robot_stopped = True
        self.source.scans_enabled = False
        rng = np.random.default_rng(1)
        deadline = time.time() + 60
        while time.time() < deadline and (self.status() or (None,))[0] != DiagnosticStatus.ERROR:
            scan = self.source.fresh_scan()
            n = len(scan.ranges)
            scan.ranges = rng.uniform(0.3, 1.2, n).astype(np.float32).tolist()
            self.inject.publish(scan)
            time.sleep(0.1)
        level, message, values = self.wait_level(DiagnosticStatus.ERROR, timeout=10)
        self.assertEqual(values["verdict"], "failing")
        self.assertIn("failing", message)
        shares = float(values["failed share"]), float(values["weak share"])
        self.assertTrue(shares[0] >= 0.3 or shares[1] >= 0.6, "shares %s: %s" % (shares, message))
        self.assertEqual(values["worst verdict of the run"], "failing")
        wait_for(lambda: self.warnings, 10, "a ROS warning that the tracking quality worsened")
        with self.lock:
            self.assertIn("fuzzy_slam: tracking quality", self.warnings[0])


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_tracking_quality", TrackingQualityOnDiagnostics,
                   sys.argv)
