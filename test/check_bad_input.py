#!/usr/bin/python3
"""rostest checker, issue 5 item 9: bad input reaches the nodelet and neither crashes it nor
changes the map. Malformed LaserScans (wrong range count, zero or contradicting
angle_increment, bad range limits, no ranges) are rejected and counted; scans with only
NaN / inf readings are not placed; a scan whose laser frame has no tf is skipped; a clockwise
scan and a scan with some NaN/inf beams are mapped; a scan stamped in the past (time going
backwards, as a looping bag) resets the map and trajectory; mapping goes on afterwards."""

import math
import os
import sys
import threading
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Path
from nav_msgs.srv import GetMap
from sensor_msgs.msg import LaserScan

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import Diagnostics, SimScanSource, known_cells, wait_for  # noqa: E402

INPUT, MAPPING = "scan input", "mapping"


class BadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_bad_input")
        cls.diag = Diagnostics()
        rospy.wait_for_service("/dynamic_map", timeout=60)
        cls.get_map = rospy.ServiceProxy("/dynamic_map", GetMap)
        cls.lock = threading.Lock()
        cls.path_lengths = []
        rospy.Subscriber("/trajectory", Path, cls._path_cb, queue_size=50)
        cls.inject = rospy.Publisher("/scan", LaserScan, queue_size=50)
        cls.source = SimScanSource(speedup=1.0)

    @classmethod
    def tearDownClass(cls):
        cls.source.stop()

    @classmethod
    def _path_cb(cls, msg):
        with cls.lock:
            cls.path_lengths.append(len(msg.poses))

    def good_scan(self):
        """A valid scan from where the robot is now (tf has odometry for its stamp)."""
        return self.source.fresh_scan()

    def counters(self):
        return {k: self.diag.number(t, k) or 0 for t, k in (
            (INPUT, "scans rejected (malformed)"), (INPUT, "scans skipped (tf)"),
            (MAPPING, "scans not placed"), (MAPPING, "scans placed"), (INPUT, "time resets"))}

    def wait_counter(self, task, key, at_least):
        return self.diag.wait_number(task, key, lambda v: v >= at_least, timeout=30)

    def test_1_bad_scans_are_refused_and_the_map_is_unchanged(self):
        wait_for(lambda: known_cells(self.get_map().map) > 0, 60, "a first map")
        self.diag.wait_number(MAPPING, "scans placed", lambda v: v >= 5)
        # The robot stands still, its odometry goes on, the stream of scans stops.
        self.source.robot_stopped = True
        self.source.scans_enabled = False
        rospy.sleep(1.0)  # let scans already queued in the nodelet drain
        before = self.get_map().map
        self.diag.wait_fresh()
        c0 = self.counters()

        def setattr_(name, value):
            return lambda s: setattr(s, name, value(s) if callable(value) else value)
        malformed = [
            setattr_("ranges", lambda s: s.ranges[:100]),  # wrong range count
            setattr_("angle_increment", 0.0),
            # contradicts angle_min < angle_max
            setattr_("angle_increment", lambda s: -s.angle_increment),
            setattr_("range_max", lambda s: s.range_min),  # empty range interval
            setattr_("ranges", []),
            setattr_("angle_min", float("nan")),
        ]
        unusable = [
            setattr_("ranges", lambda s: [float("nan")] * len(s.ranges)),
            setattr_("ranges", lambda s: [float("inf")] * len(s.ranges)),
        ]
        no_tf = [setattr_("header", lambda s: type(s.header)(s.header.seq, s.header.stamp,
                                                            "laser_nobody_publishes"))]
        for spoil in malformed + unusable + no_tf:
            scan = self.good_scan()  # fresh each time: distinct stamps
            spoil(scan)
            self.inject.publish(scan)
            rospy.sleep(0.1)

        self.wait_counter(INPUT, "scans rejected (malformed)",
                          c0["scans rejected (malformed)"] + len(malformed))
        self.wait_counter(MAPPING, "scans not placed", c0["scans not placed"] + len(unusable))
        self.wait_counter(INPUT, "scans skipped (tf)", c0["scans skipped (tf)"] + 1)
        after = self.get_map().map
        self.assertEqual(before.info.width, after.info.width)
        self.assertEqual(before.info.height, after.info.height)
        self.assertEqual(before.data, after.data, "bad input changed the map")
        self.assertEqual(self.counters()["scans placed"], c0["scans placed"],
                         "a bad scan was placed")

    def test_2_unusual_but_valid_scans_are_mapped(self):
        self.diag.wait_fresh()
        c0 = self.counters()
        # Clockwise: the same beams listed from the left, negative increment.
        s = self.good_scan()
        s.ranges = list(reversed(s.ranges))
        s.angle_min, s.angle_max = s.angle_max, s.angle_min
        s.angle_increment = -s.angle_increment
        self.inject.publish(s)
        rospy.sleep(0.2)
        # Some NaN / inf / negative-inf beams in an otherwise good scan.
        s = self.good_scan()
        for k in range(0, len(s.ranges), 3):
            s.ranges[k] = (float("nan"), float("inf"), float("-inf"))[k % 9 // 3]
        self.inject.publish(s)
        self.wait_counter(MAPPING, "scans placed", c0["scans placed"] + 2)

    def test_3_time_going_backwards_resets_the_map(self):
        self.source.robot_stopped = False
        self.source.scans_enabled = True
        self.source.wait_scans(10)
        with self.lock:
            del self.path_lengths[:]
        wait_for(lambda: self.path_lengths and self.path_lengths[-1] > 10, 30,
                 "a trajectory of more than 10 poses")
        # A looping bag: a scan of two seconds ago, sent again as it was (its odometry is
        # still in tf), so that the map after the reset starts consistent with the odometry.
        old = self.source.last_scan
        self.source.wait_scans(20)
        self.source.robot_stopped = True
        self.source.scans_enabled = False
        rospy.sleep(0.5)
        self.diag.wait_fresh()
        c0 = self.counters()
        self.inject.publish(old)
        self.wait_counter(INPUT, "time resets", c0["time resets"] + 1)
        # The reset dropped the old trajectory: the next path starts again.
        with self.lock:
            del self.path_lengths[:]
        self.source.robot_stopped = False
        self.source.scans_enabled = True
        wait_for(lambda: self.path_lengths, 30, "a trajectory after the reset")
        with self.lock:
            self.assertLessEqual(self.path_lengths[0], 3, self.path_lengths)
        # ... and mapping goes on.
        wait_for(lambda: known_cells(self.get_map().map) > 0, 60, "a map after the reset")

    def test_4_lost_after_max_consecutive_failures(self):
        # The launch file sets mapper/max_consecutive_failures 4: four scans in a row that
        # cannot be placed make the mapping diagnostics say "lost" (not only from 10 on).
        self.source.robot_stopped = True
        self.source.scans_enabled = False
        rospy.sleep(1.0)
        self.diag.wait_fresh()
        c0 = self.counters()
        for _ in range(4):
            scan = self.good_scan()
            scan.ranges = [float("nan")] * len(scan.ranges)
            self.inject.publish(scan)
            rospy.sleep(0.1)
        self.wait_counter(MAPPING, "scans not placed", c0["scans not placed"] + 4)
        self.diag.wait_fresh()
        level, message, values = self.diag.status[MAPPING]
        self.assertEqual(int(values["consecutive scans not placed"]), 4, values)
        self.assertEqual(level, DiagnosticStatus.WARN, message)
        self.assertIn("lost", message)
        # One placed scan and it maps again.
        self.inject.publish(self.good_scan())
        self.wait_counter(MAPPING, "scans placed", c0["scans placed"] + 1)
        self.diag.wait_fresh()
        self.assertNotIn("lost", self.diag.status[MAPPING][1])


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_bad_input", BadInput, sys.argv)
