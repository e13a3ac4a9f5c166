#!/usr/bin/python3
"""rostest checker: the launch files start cleanly. `roslaunch --nodes` lists the
expected nodes for each, and a short run of each maps something and stops with exit code 0:
scan_topic.launch fed by the simulated robot, urg04lx.launch (driver mode) against the
virtual URG-04LX of scripts/urg_emulator.py on TCP, bag.launch on a bag made by
log_to_rosbag from MRPT's own SENA data set (a Debian dependency), localization.launch on a
state mapped offline from that data set (it serves the saved map). bag.launch turns on
/use_sim_time, so it runs last."""

import os
import signal
import socket
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest
from nav_msgs.msg import OccupancyGrid

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import (PACKAGE_DIR, SimScanSource, find_executable,  # noqa: E402
                                known_cells, log_to_bag, wait_for)

MRPT_RAWLOG = "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LaunchFiles(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_launch_files")
        cls.tmp = tempfile.mkdtemp(prefix="fuzzy_slam_launch_")
        cls.map_known = 0
        rospy.Subscriber("/map", OccupancyGrid, cls._map_cb, queue_size=2)

    @classmethod
    def _map_cb(cls, msg):
        cls.map_known = known_cells(msg)

    def list_nodes(self, launch, *args):
        r = subprocess.run(["roslaunch", "--nodes", "fuzzy_slam", launch] + list(args),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout)
        return r.stdout.split()

    def short_run(self, launch, args, until_map=True):
        """roslaunch on the test's master; wait for a map; SIGINT; expect a clean exit."""
        type(self).map_known = 0
        log = open(os.path.join(self.tmp, launch + ".log"), "w+")
        p = subprocess.Popen(["roslaunch", "fuzzy_slam", launch] + args, stdout=log,
                             stderr=subprocess.STDOUT)
        try:
            rospy.wait_for_service("/fuzzy_slam/pause", timeout=60)
            if until_map:
                wait_for(lambda: self.map_known > 0, 120, "a map from %s" % launch)
        finally:
            p.send_signal(signal.SIGINT)
            code = p.wait(timeout=60)
            log.seek(0)
            out = log.read()
            log.close()
        self.assertEqual(code, 0, out[-3000:])
        self.assertNotIn("[FATAL]", out)
        self.assertNotIn("process has died", out)
        return out

    def test_1_nodes_of_each_launch_file(self):
        self.assertEqual(sorted(self.list_nodes("scan_topic.launch")),
                         ["/fuzzy_slam", "/fuzzy_slam_manager"])
        self.assertEqual(sorted(self.list_nodes("scan_topic.launch", "standalone:=true")),
                         ["/fuzzy_slam"])
        self.assertEqual(sorted(self.list_nodes("urg04lx.launch", "rviz:=true")),
                         ["/fuzzy_slam", "/fuzzy_slam_manager", "/rviz"])
        self.assertEqual(sorted(self.list_nodes("bag.launch", "bag:=/tmp/none.bag")),
                         ["/fuzzy_slam", "/fuzzy_slam_manager", "/player"])
        self.assertEqual(sorted(self.list_nodes("localization.launch", "state_file:=/tmp/x.fzs")),
                         ["/fuzzy_slam", "/fuzzy_slam_manager"])
        # state_file is required: roslaunch refuses the file without it.
        r = subprocess.run(["roslaunch", "--nodes", "fuzzy_slam", "localization.launch"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=60)
        self.assertNotEqual(r.returncode, 0, r.stdout)
        self.assertIn("state_file", r.stdout)

    def test_2_scan_topic_launch_maps_a_scan_topic(self):
        source = SimScanSource()
        try:
            self.short_run("scan_topic.launch", ["rviz:=false"])
        finally:
            source.stop()

    def test_3_urg04lx_launch_drives_the_virtual_urg(self):
        port = free_port()
        emulator = subprocess.Popen(
            [sys.executable, os.path.join(PACKAGE_DIR, "scripts", "urg_emulator.py"), "--tcp",
             str(port), "--source", "sim"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            universal_newlines=True)
        try:
            ready = emulator.stdout.readline()
            self.assertIn("READY", ready)
            self.short_run("urg04lx.launch", ["ip_address:=127.0.0.1", "ip_port:=%d" % port])
        finally:
            emulator.terminate()
            emulator.wait(timeout=30)

    def test_3b_localization_launch_serves_the_saved_map(self):
        # A state mapped offline from MRPT's SENA log; the launch file serves its map at
        # start (before any scan: localization publishes the saved map once, latched).
        state = os.path.join(self.tmp, "sena.fzs")
        if not os.path.exists(MRPT_RAWLOG):
            self.skipTest("MRPT data set absent: %s (Debian package mrpt-common)" % MRPT_RAWLOG)
        r = subprocess.run([find_executable("fuzzy_slam_offline"), "--input", MRPT_RAWLOG,
                            "--output", os.path.join(self.tmp, "sena"), "--sensor", "sick_lms",
                            "--max-scans", "150", "--quiet", "--save-state", state],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout)
        out = self.short_run("localization.launch", ["state_file:=" + state])
        self.assertNotIn("[ERROR]", out)

    def test_4_bag_launch_plays_a_bag(self):
        if not os.path.exists(MRPT_RAWLOG):
            self.skipTest("MRPT data set absent: %s (Debian package mrpt-common)" % MRPT_RAWLOG)
        bag = os.path.join(self.tmp, "sena.bag")
        r = log_to_bag(MRPT_RAWLOG, bag, "--max-scans", "150")
        self.assertEqual(r.returncode, 0, r.stdout)
        self.short_run("bag.launch", ["bag:=" + bag, "sensor_profile:=sick_lms", "rate:=2"])


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_launch_files", LaunchFiles, sys.argv)
