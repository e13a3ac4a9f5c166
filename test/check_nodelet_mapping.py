#!/usr/bin/python3
"""rostest checker: the FuzzySlamNodelet, loaded into a nodelet manager, maps the simulated
corridor (map appears and grows, map -> odom on tf, pose), and its services do what they
say: pause stops map updates, save_map writes map_server files that read back to the same
map (and reports an unwritable path), reset clears the map, mapping resumes after."""

import os
import shutil
import subprocess
import sys
import tempfile
import threading
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Pose2D, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap
from std_srvs.srv import Empty, SetBool

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import Diagnostics, SimScanSource, known_cells, wait_for  # noqa: E402

from fuzzy_slam.srv import LoadState, SaveMap, SaveState  # noqa: E402


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    # P5 header: magic, optional comments, width height, maxval, one whitespace byte.
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    assert fields[0] == b"P5", fields[0]
    width, height, maxval = int(fields[1]), int(fields[2]), int(fields[3])
    return width, height, maxval, data[pos + 1:]


def read_yaml(path):
    import yaml
    with open(path) as f:
        return yaml.safe_load(f)


class NodeletMapping(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_nodelet_mapping")
        cls.lock = threading.Lock()
        cls.maps = []
        cls.poses = []
        rospy.Subscriber("/map", OccupancyGrid, cls._map_cb, queue_size=5)
        rospy.Subscriber("/pose", PoseWithCovarianceStamped, cls._pose_cb, queue_size=50)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.diagnostics = Diagnostics()
        for s in ("/dynamic_map", "/fuzzy_slam/pause", "/fuzzy_slam/reset", "/fuzzy_slam/save_map",
                  "/fuzzy_slam/save_state", "/fuzzy_slam/load_state"):
            rospy.wait_for_service(s, timeout=60)
        cls.get_map = rospy.ServiceProxy("/dynamic_map", GetMap)
        cls.pause = rospy.ServiceProxy("/fuzzy_slam/pause", SetBool)
        cls.reset = rospy.ServiceProxy("/fuzzy_slam/reset", Empty)
        cls.save_map = rospy.ServiceProxy("/fuzzy_slam/save_map", SaveMap)
        cls.save_state = rospy.ServiceProxy("/fuzzy_slam/save_state", SaveState)
        cls.load_state = rospy.ServiceProxy("/fuzzy_slam/load_state", LoadState)
        cls.source = SimScanSource(speedup=1.0)
        cls.tmp = tempfile.mkdtemp(prefix="fuzzy_slam_test_")

    @classmethod
    def tearDownClass(cls):
        cls.source.stop()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def _map_cb(cls, msg):
        with cls.lock:
            cls.maps.append((msg.header.stamp, msg.info.width, msg.info.height, known_cells(msg)))

    @classmethod
    def _pose_cb(cls, msg):
        with cls.lock:
            cls.poses.append(msg)

    def latest_known(self):
        with self.lock:
            return self.maps[-1][3] if self.maps else 0

    def test_1_map_appears_and_grows(self):
        first = wait_for(self.latest_known, 60, "a /map with known cells")
        self.assertGreater(first, 0)
        # The robot drives on down the corridor: the map must cover more of it.
        grown = wait_for(lambda: self.latest_known() > first * 1.5 and self.latest_known(), 120,
                         "the map to grow by half (first map: %d known cells)" % first)
        self.assertGreater(grown, first)
        with self.lock:
            last = self.poses[-1]
        self.assertEqual(last.header.frame_id, "map")

    def test_1b_fuzzy_layers_for_late_subscribers(self):
        # Subscribed only now: the nodelet publishes layers only while someone listens.
        got = {}
        subs = [rospy.Subscriber(t, OccupancyGrid, lambda m, t=t: got.__setitem__(t, m))
                for t in ("/fuzzy_map", "/fuzzy_occupied", "/fuzzy_space")]
        try:
            wait_for(lambda: len(got) == 3, 30, "the three fuzzy layers")
        finally:
            for sub in subs:
                sub.unregister()
        for topic, grid in got.items():
            values = set(grid.data)
            self.assertTrue(values <= set(range(-1, 101)), topic)
            self.assertEqual(len(grid.data), grid.info.width * grid.info.height, topic)
        # Walls are seen with high confidence, free space likewise.
        self.assertGreater(max(got["/fuzzy_occupied"].data), 60)
        self.assertGreater(max(got["/fuzzy_space"].data), 90)
        # Eq. 7 over free space: min(max(u, mu_o), 1 - mu_s) is low there.
        self.assertLess(min(v for v in got["/fuzzy_map"].data if v >= 0), 10)

    def test_2_map_to_odom_on_tf(self):
        t = self.tf_buffer.lookup_transform("map", "odom", rospy.Time(0), rospy.Duration(10))
        self.assertEqual(t.header.frame_id, "map")
        self.assertEqual(t.child_frame_id, "odom")
        # The whole chain the nodelet promises: map -> odom -> base_link -> laser.
        self.tf_buffer.lookup_transform("map", "laser", rospy.Time(0), rospy.Duration(10))
        # The published pose agrees with tf: map -> base_link at the pose's stamp.
        with self.lock:
            pose = self.poses[-1]
        tb = self.tf_buffer.lookup_transform("map", "base_link", pose.header.stamp,
                                             rospy.Duration(5))
        self.assertAlmostEqual(tb.transform.translation.x, pose.pose.pose.position.x, delta=0.02)
        self.assertAlmostEqual(tb.transform.translation.y, pose.pose.pose.position.y, delta=0.02)

    def test_3_pause_stops_updates(self):
        r = self.pause(True)
        self.assertTrue(r.success, r.message)
        before = self.get_map().map
        self.assertGreater(known_cells(before), 0)
        paused_before = self.diagnostics.number("scan input", "scans ignored while paused") or 0
        self.source.wait_scans(20)
        after = self.get_map().map
        self.assertEqual(before.info.width, after.info.width)
        self.assertEqual(before.info.height, after.info.height)
        self.assertEqual(before.data, after.data, "the map changed while paused")
        self.diagnostics.wait_number("scan input", "scans ignored while paused",
                                     lambda v: v >= paused_before + 10)

    def test_4_save_map_writes_files_that_read_back(self):
        # Still paused (test 3): the map cannot change under us.
        grid = self.get_map().map
        prefix = os.path.join(self.tmp, "saved_map")
        r = self.save_map(prefix)
        self.assertTrue(r.success, r.message)
        for f in r.files:
            self.assertTrue(os.path.isfile(f), f)
        for suffix in (".yaml", ".pgm", "_occupied.png", "_space.png", "_combined.png"):
            self.assertIn(prefix + suffix, r.files)
        meta = read_yaml(prefix + ".yaml")
        self.assertAlmostEqual(meta["resolution"], grid.info.resolution, places=5)
        self.assertAlmostEqual(meta["origin"][0], grid.info.origin.position.x, places=4)
        self.assertAlmostEqual(meta["origin"][1], grid.info.origin.position.y, places=4)
        width, height, maxval, pixels = read_pgm(os.path.join(self.tmp, meta["image"]))
        self.assertEqual((width, height), (grid.info.width, grid.info.height))
        self.assertEqual(len(pixels), width * height)
        # map_server's reading of the PGM gives back the same cells (PGM row 0 = top).
        for cy in range(0, height, 7):
            row = pixels[(height - 1 - cy) * width:(height - cy) * width]
            for cx in range(0, width, 5):
                v = grid.data[cy * width + cx]
                expected = 0 if v == 100 else 254 if v == 0 else 205
                self.assertEqual(row[cx], expected, "cell (%d, %d)" % (cx, cy))
        self.assertEqual(sum(1 for p in pixels if p == 0), sum(1 for v in grid.data if v == 100))

        bad = self.save_map("/nonexistent_dir_for_fuzzy_slam/map")
        self.assertFalse(bad.success)
        self.assertIn("/nonexistent_dir_for_fuzzy_slam/map", bad.message)

    def test_4b_save_state_then_load_state_gives_the_map_back(self):
        # Still paused: the state saved is the map served now.
        path = os.path.join(self.tmp, "state.fzs")
        r = self.save_state(path)
        self.assertTrue(r.success, r.message)
        self.assertIn(path, r.message)
        self.assertGreater(os.path.getsize(path), 0)
        # /map as the save published it (latched; paused, nothing after): the map a load of
        # the file draws.
        saved = rospy.wait_for_message("/map", OccupancyGrid, timeout=30)
        self.assertGreater(known_cells(saved), 0)
        self.reset()
        self.assertEqual(known_cells(self.get_map().map), 0)
        r = self.load_state(path, False, Pose2D())
        self.assertTrue(r.success, r.message)
        self.assertIn("loaded " + path, r.message)
        loaded = self.get_map().map
        self.assertEqual((loaded.info.width, loaded.info.height),
                         (saved.info.width, saved.info.height))
        self.assertEqual(loaded.data, saved.data, "the loaded map is not the one the save published")
        # A file that is not a state, or none: refused, and the map stays.
        junk = os.path.join(self.tmp, "junk.fzs")
        with open(junk, "wb") as f:
            f.write(b"P5\n2 2\n255\n\x00\x00\x00\x00")
        bad = self.load_state(junk, False, Pose2D())
        self.assertFalse(bad.success)
        self.assertIn(junk + ": not a fuzzy_slam state file", bad.message)
        missing = self.load_state(os.path.join(self.tmp, "absent.fzs"), False, Pose2D())
        self.assertFalse(missing.success)
        self.assertIn("cannot open", missing.message)
        self.assertEqual(self.get_map().map.data, saved.data, "a refused load changed the map")
        unwritable = self.save_state("/nonexistent_dir_for_fuzzy_slam/state.fzs")
        self.assertFalse(unwritable.success)
        self.assertIn("/nonexistent_dir_for_fuzzy_slam/state.fzs", unwritable.message)

    def test_4c_state_file_is_loaded_at_start(self):
        # A second node (in /resumed, no scans) started with ~state_file: the saved map is
        # served at once; with a file that is not a state it starts empty and says why.
        path = os.path.join(self.tmp, "state.fzs")  # test 4b's, the map served now (paused)
        saved = self.get_map().map
        junk = os.path.join(self.tmp, "junk.fzs")
        for state, expect_map in ((path, True), (junk, False)):
            log = open(os.path.join(self.tmp, "resumed.log"), "w+")
            node = subprocess.Popen(["rosrun", "fuzzy_slam", "fuzzy_slam_node", "__ns:=/resumed",
                                     "_state_file:=" + state], stdout=log, stderr=subprocess.STDOUT)
            try:
                rospy.wait_for_service("/resumed/dynamic_map", timeout=60)
                grid = rospy.ServiceProxy("/resumed/dynamic_map", GetMap)().map
                if expect_map:
                    self.assertEqual(grid.data, saved.data, "the map loaded at start")
                else:
                    self.assertEqual(known_cells(grid), 0)
            finally:
                node.terminate()
                node.wait(30)
            log.seek(0)
            text = log.read()
            log.close()
            if not expect_map:  # an error, on stderr (unbuffered)
                self.assertIn("~state_file not loaded, mapping from scratch: " + junk, text)

    def test_5_reset_clears_and_mapping_resumes(self):
        self.assertGreater(known_cells(self.get_map().map), 0)
        self.reset()
        cleared = self.get_map().map
        self.assertEqual(known_cells(cleared), 0, "reset left %d known cells" % known_cells(cleared))
        r = self.pause(False)
        self.assertTrue(r.success)
        wait_for(lambda: known_cells(self.get_map().map) > 0, 60, "mapping to resume after reset")


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_nodelet_mapping", NodeletMapping, sys.argv)
