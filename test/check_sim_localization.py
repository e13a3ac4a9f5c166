#!/usr/bin/python3
"""rostest checker: localization on a saved map. Phase 1 maps the simulated corridor loop
for a lap and saves the state (~save_state). Phase 2 starts fuzzy_slam_node in
mapper/mode localization on that file with the robot elsewhere on the route and its
odometry starting at zero there: the diagnostics say relocalizing before any scan, then
localized; tf map -> base_link matches the simulator's truth (in the saved map's frame);
/map is the saved map, sent once; ~load_state takes it again and relocalizes. Without a usable ~state_file the mode refuses to start."""

import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Pose2D, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap
from std_srvs.srv import SetBool

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import (Diagnostics, SimScanSource, known_cells, relative,  # noqa: E402
                                wait_for, yaw_of)

from fuzzy_slam.srv import LoadState, SaveState  # noqa: E402

SPEEDUP = 2.0
MAP_SECONDS = 110.0  # simulated driving mapped in phase 1: a lap of the loop (about 38 m)
START_AFTER = 30.0  # phase 2: the robot starts this far along the route (s of driving)
# Accuracy of the localized pose against the truth (the mapped map's own error included).
MAX_XY_ERROR = 0.15  # m
MAX_YAW_ERROR = math.radians(3.0)


def compose(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1],
            math.atan2(math.sin(a[2] + b[2]), math.cos(a[2] + b[2])))


def inverse(p):
    c, s = math.cos(p[2]), math.sin(p[2])
    return (-c * p[0] - s * p[1], s * p[0] - c * p[1], -p[2])


def pose_of(msg):
    p = msg.pose.pose
    return (p.position.x, p.position.y, yaw_of(p.orientation))


class SimLocalization(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_sim_localization")
        cls.tmp = tempfile.mkdtemp(prefix="fuzzy_slam_loc_")
        cls.state = os.path.join(cls.tmp, "corridor.fzs")
        cls.lock = threading.Lock()
        cls.poses = []
        cls.maps = []
        rospy.Subscriber("/pose", PoseWithCovarianceStamped, cls._pose_cb, queue_size=50)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.diagnostics = Diagnostics()
        cls.map_to_world = None  # the saved map's frame in the simulator's world

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def _pose_cb(cls, msg):
        with cls.lock:
            cls.poses.append(msg)

    @classmethod
    def _map_cb(cls, msg):
        with cls.lock:
            cls.maps.append(msg)

    def start_node(self, name, *params):
        log = open(os.path.join(self.tmp, name + ".log"), "w+")
        node = subprocess.Popen(["rosrun", "fuzzy_slam", "fuzzy_slam_node", "_sensor/profile:=urg04lx"]
                                + list(params), stdout=log, stderr=subprocess.STDOUT)
        return node, log

    def stop_node(self, node, log):
        node.terminate()
        node.wait(30)
        log.seek(0)
        text = log.read()
        log.close()
        return text

    def test_1_map_a_lap_and_save(self):
        node, log = self.start_node("mapping")
        source = None
        try:
            rospy.wait_for_service("/fuzzy_slam/save_state", timeout=60)
            source = SimScanSource(speedup=SPEEDUP)
            wait_for(lambda: source.sim.tick_count * source.sim.dt >= MAP_SECONDS,
                     MAP_SECONDS / SPEEDUP + 120, "a lap of the corridor")
            r = rospy.ServiceProxy("/fuzzy_slam/pause", SetBool)(True)
            self.assertTrue(r.success, r.message)
            r = rospy.ServiceProxy("/fuzzy_slam/save_state", SaveState)(self.state)
            self.assertTrue(r.success, r.message)
            saved = rospy.ServiceProxy("/dynamic_map", GetMap)().map
            type(self).saved_known = known_cells(saved)
            self.assertGreater(self.saved_known, 1000)
            # The map frame in the world: the last mapped pose against its truth.
            with self.lock:
                last = [p for p in self.poses if p.header.stamp.to_nsec() in source.truth][-1]
            truth = source.truth[last.header.stamp.to_nsec()]
            type(self).map_to_world = compose(pose_of(last), inverse(truth))
        finally:
            if source:
                source.stop()
            text = self.stop_node(node, log)
        self.assertNotIn("[FATAL]", text)

    def test_2_localization_needs_a_state_file(self):
        for params, expect in (([], "needs parameter state_file"),
                               (["_state_file:=" + os.path.join(self.tmp, "absent.fzs")],
                                "~state_file not loaded")):
            r = subprocess.run(["rosrun", "fuzzy_slam", "fuzzy_slam_node", "__ns:=/refused",
                                "_mapper/mode:=localization"] + params,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               universal_newlines=True, timeout=60)
            self.assertNotEqual(r.returncode, 0, r.stdout)
            self.assertIn(expect, r.stdout)

    def test_3_localizes_in_the_saved_map(self):
        self.assertIsNotNone(self.map_to_world, "phase 1 did not save a map")
        with self.lock:
            self.poses[:] = []
        self.tf_buffer.clear()  # phase 1's map -> odom and odometry
        node, log = self.start_node("localization", "_mapper/mode:=localization",
                                    "_state_file:=" + self.state)
        source = None
        try:
            # Before any scan: the pose is unknown.
            wait_for(lambda: self.diagnostics.value("localization", "state") is not None, 60,
                     "the localization diagnostics")
            level, message, _ = self.diagnostics.status["localization"]
            self.assertEqual(level, DiagnosticStatus.WARN, message)
            self.assertIn("relocalizing", message)
            self.assertFalse(self.tf_buffer.can_transform("map", "odom", rospy.Time(0)),
                             "map -> odom before the robot was placed")
            rospy.Subscriber("/map", OccupancyGrid, self._map_cb, queue_size=5)
            source = SimScanSource(speedup=SPEEDUP, seed=2, start_after=START_AFTER)
            wait_for(lambda: self.diagnostics.value("localization", "state") == "localized",
                     120, "localized")
            self.assertEqual(self.diagnostics.status["localization"][0], DiagnosticStatus.OK)
            # Compare a few seconds of tracking: tf map -> base_link at scans' stamps.
            source.wait_scans(30)
            errors = []
            for stamp_ns, truth in sorted(source.truth.items())[-25:-5]:
                stamp = rospy.Time(0, stamp_ns)
                try:
                    t = self.tf_buffer.lookup_transform("map", "base_link", stamp,
                                                        rospy.Duration(2))
                except tf2_ros.TransformException:
                    continue
                tf_pose = (t.transform.translation.x, t.transform.translation.y,
                           yaw_of(t.transform.rotation))
                d = relative(compose(self.map_to_world, truth), tf_pose)
                errors.append((math.hypot(d[0], d[1]), abs(d[2])))
            self.assertGreaterEqual(len(errors), 10, "map -> base_link at the scans' stamps")
            worst_xy = max(e[0] for e in errors)
            worst_yaw = max(e[1] for e in errors)
            rospy.loginfo("localized: worst %.3f m, %.2f deg over %d scans", worst_xy,
                          math.degrees(worst_yaw), len(errors))
            self.assertLess(worst_xy, MAX_XY_ERROR)
            self.assertLess(worst_yaw, MAX_YAW_ERROR)
            self.assertGreaterEqual(self.diagnostics.number("localization", "relocalizations"), 1)
            # /map: the saved map, latched, sent once (it does not change).
            with self.lock:
                maps = list(self.maps)
            self.assertEqual(len(maps), 1, "/map sent %d times" % len(maps))
            self.assertEqual(known_cells(maps[0]), self.saved_known)
            # ~load_state (empty path: ~state_file) takes the map again and relocalizes.
            r = rospy.ServiceProxy("/fuzzy_slam/load_state", LoadState)("", False, Pose2D())
            self.assertTrue(r.success, r.message)
            self.assertIn("localizing in it, the pose unknown", r.message)
            self.diagnostics.wait_number("localization", "relocalizations", lambda n: n >= 2, 120)
            wait_for(lambda: self.diagnostics.value("localization", "state") == "localized",
                     60, "localized again")
        finally:
            if source:
                source.stop()
            text = self.stop_node(node, log)
        self.assertNotIn("[FATAL]", text)


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_sim_localization", SimLocalization, sys.argv)
