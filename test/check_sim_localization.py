#!/usr/bin/python3
"""rostest checker: localization on a saved map. Phase 1 maps the simulated corridor loop
for a lap and saves the state (~save_state). Phase 2 starts fuzzy_slam_node in
mapper/mode localization on that file with the robot elsewhere on the route and its
odometry starting at zero there: the diagnostics say relocalizing before any scan, then
localized; tf map -> base_link matches the simulator's truth (in the saved map's frame);
/map is the saved map, sent once; ~load_state takes it again and relocalizes. Without a usable ~state_file the mode refuses to start.
Phase 3, the kidnapped robot: localized, then carried elsewhere (Simulation.teleport, the
odometry unaware): within MAX_SCANS_TO_NOTICE scans the poses stop and the `localization`
diagnostics leave OK (`mapping` stays OK: the map is frozen), tf keeps the last good
map -> odom while not localized, then localized again and tf against the truth as in phase 2."""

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
# Phase 3, the kidnapped robot: tracked on the east leg, carried to the west leg (world frame,
# 12 m away, heading south instead of north); its odometry does not see it.
KIDNAP_TO = (-2.0, 4.5)
# Scans after the jump by which the tracking must have noticed it (no pose published): the
# global check of the tracked pose runs at most every relocalization/check_every (20) scans.
MAX_SCANS_TO_NOTICE = 20
# map -> odom while not localized against the last good one (a tracking correction or two).
HELD_XY = 0.02  # m
HELD_YAW = math.radians(0.5)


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
        cls.tf_buffer = tf2_ros.Buffer(rospy.Duration(120))  # phase 3 looks a while back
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

    def start_localizing(self, name):
        """A node in localization mode on phase 1's state, what earlier phases heard of poses
        and tf forgotten."""
        with self.lock:
            self.poses[:] = []
        self.tf_buffer.clear()
        return self.start_node(name, "_mapper/mode:=localization", "_state_file:=" + self.state)

    def stop_node(self, node, log):
        node.terminate()
        node.wait(30)
        log.seek(0)
        text = log.read()
        log.close()
        return text

    def tf_pose(self, parent, child, stamp):
        """tf parent -> child at stamp (x, y, yaw), None when tf has none."""
        try:
            t = self.tf_buffer.lookup_transform(parent, child, stamp, rospy.Duration(2))
        except tf2_ros.TransformException:
            return None
        return (t.transform.translation.x, t.transform.translation.y,
                yaw_of(t.transform.rotation))

    def assert_tracks_the_truth(self, source, what, after_ns=0):
        """tf map -> base_link at the stamps of 20 recent scans (later than after_ns)
        within MAX_XY_ERROR / MAX_YAW_ERROR of the simulator's truth in the map's frame."""
        errors = []
        recent = [e for e in sorted(source.truth.copy().items()) if e[0] > after_ns][-25:-5]
        for stamp_ns, truth in recent:
            tf_pose = self.tf_pose("map", "base_link", rospy.Time(0, stamp_ns))
            if tf_pose is None:
                continue
            d = relative(compose(self.map_to_world, truth), tf_pose)
            errors.append((math.hypot(d[0], d[1]), abs(d[2])))
        self.assertGreaterEqual(len(errors), 10, "map -> base_link at the scans' stamps")
        worst_xy = max(e[0] for e in errors)
        worst_yaw = max(e[1] for e in errors)
        rospy.loginfo("%s: worst %.3f m, %.2f deg over %d scans", what, worst_xy,
                      math.degrees(worst_yaw), len(errors))
        self.assertLess(worst_xy, MAX_XY_ERROR)
        self.assertLess(worst_yaw, MAX_YAW_ERROR)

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
            # /map as the save published it (latched; paused, nothing after): the map a load
            # of the file draws, what phase 2's /map must be.
            saved = rospy.wait_for_message("/map", OccupancyGrid, timeout=30)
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
        node, log = self.start_localizing("localization")  # phase 1's map -> odom forgotten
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
            self.assert_tracks_the_truth(source, "localized")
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

    def test_4_relocalizes_after_a_kidnapping(self):
        self.assertIsNotNone(self.map_to_world, "phase 1 did not save a map")
        self.diagnostics.clear()  # phase 2's node said localized
        node, log = self.start_localizing("kidnapping")
        source = None
        try:
            wait_for(lambda: self.diagnostics.value("localization", "state") is not None, 60,
                     "the localization diagnostics")
            source = SimScanSource(speedup=SPEEDUP, seed=3, start_after=START_AFTER)
            wait_for(lambda: self.diagnostics.value("localization", "state") == "localized",
                     120, "localized")
            source.wait_scans(30)
            self.assert_tracks_the_truth(source, "before the kidnapping")
            relocalizations = self.diagnostics.number("localization", "relocalizations")
            seen = self.diagnostics.seen("localization")
            seen_mapping = self.diagnostics.seen("mapping")
            with self.lock:
                posed_before = len(self.poses)
            jump_ns = source.last_tick[0].to_nsec()
            placed = source.teleport(*KIDNAP_TO)
            rospy.loginfo("kidnapped at %.3f to (%.2f, %.2f, %.0f deg)", jump_ns * 1e-9,
                          placed[0], placed[1], math.degrees(placed[2]))
            # The global search places the robot again.
            self.diagnostics.wait_number("localization", "relocalizations",
                                         lambda n: n >= relocalizations + 1, 120)
            wait_for(lambda: self.diagnostics.value("localization", "state") == "localized",
                     60, "localized again")
            source.wait_scans(30)
            # The scans after the jump: first (wrongly) tracked ones, then the ones not
            # localized (no pose), then the relocalized ones.
            with self.lock:
                posed = {p.header.stamp.to_nsec() for p in self.poses[posed_before:]}
            # Up to the newest pose heard: a scan just sent may not have its pose yet.
            newest = max(posed) if posed else jump_ns
            scans = sorted(ns for ns in source.truth.copy() if jump_ns < ns <= newest)
            unposed = [i for i, ns in enumerate(scans) if ns not in posed]
            after = self.diagnostics.since("localization", seen)
            rle = []
            for i, ns in enumerate(scans):
                c = "P" if ns in posed else "u"
                if rle and rle[-1][0] == c:
                    rle[-1][1] += 1
                else:
                    rle.append([c, 1])
            rospy.loginfo("after the jump, scans posed (P) and not (u): %s", rle)
            mapping = self.diagnostics.since("mapping", seen_mapping)
            rospy.loginfo("after the jump: %s scans tracked, %d not localized, posed again "
                          "from scan %s; localization diagnostics %s; mapping %s",
                          unposed[0] if unposed else "all", len(unposed),
                          unposed[-1] + 1 if unposed else "-", after, mapping)
            self.assertTrue(unposed, "a pose for every scan after the jump")
            self.assertLessEqual(unposed[0], MAX_SCANS_TO_NOTICE)
            # No false pose once noticed: every pose from then on is the truth.
            with self.lock:
                late = [p for p in self.poses[posed_before:]
                        if p.header.stamp.to_nsec() in source.truth and
                        p.header.stamp.to_nsec() >= scans[MAX_SCANS_TO_NOTICE]]
            self.assertGreater(len(late), 10)
            off = [relative(compose(self.map_to_world, source.truth[p.header.stamp.to_nsec()]),
                            pose_of(p)) for p in late]
            worst_xy = max(math.hypot(d[0], d[1]) for d in off)
            worst_yaw = max(abs(d[2]) for d in off)
            rospy.loginfo("poses from scan %d after the jump on: worst %.3f m, %.2f deg over %d",
                          MAX_SCANS_TO_NOTICE, worst_xy, math.degrees(worst_yaw), len(late))
            self.assertLess(worst_xy, MAX_XY_ERROR)
            self.assertLess(worst_yaw, MAX_YAW_ERROR)
            # The diagnostics left OK (WARN relocalizing or ERROR lost, the last good
            # transform kept on tf) and came back to OK.
            left = [(lv, m) for lv, m in after if lv != DiagnosticStatus.OK]
            self.assertTrue(left, "the localization diagnostics never left OK: %s" % after)
            for level, message in left:
                self.assertIn((level, message.split(":")[0]),
                              ((DiagnosticStatus.WARN, "relocalizing"),
                               (DiagnosticStatus.ERROR, "lost")))
                self.assertIn("the last good transform stays on tf", message)
            self.assertEqual(after[-1][0], DiagnosticStatus.OK)
            # `mapping` does not repeat it: in localization mode it says the map is frozen.
            self.assertTrue(mapping)
            for level, message in mapping:
                self.assertEqual(level, DiagnosticStatus.OK, message)
                self.assertIn("map frozen", message)
            # While not localized, map -> odom stays the last good one: where the scans before
            # the jump put it (up to a last correction), not moved by the lost tracking.
            good = self.tf_pose("map", "odom", rospy.Time(0, jump_ns))
            held = [self.tf_pose("map", "odom", rospy.Time(0, scans[i])) for i in unposed]
            self.assertNotIn(None, held)
            moved = max(math.hypot(h[0] - good[0], h[1] - good[1]) for h in held)
            turned = max(abs(relative(good, h)[2]) for h in held)
            rospy.loginfo("map -> odom while not localized: %.4f m, %.3f deg from the last good",
                          moved, math.degrees(turned))
            self.assertLess(moved, HELD_XY)
            self.assertLess(turned, HELD_YAW)
            # Relocalized: the truth again, from the first pose after the gap on.
            self.assert_tracks_the_truth(source, "relocalized after the kidnapping",
                                         after_ns=scans[unposed[-1]])
        finally:
            if source:
                source.stop()
            text = self.stop_node(node, log)
        self.assertNotIn("[FATAL]", text)


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_sim_localization", SimLocalization, sys.argv)
