#!/usr/bin/python3
"""rostest checker, issue 5 item 9 with a real looping bag: `rosbag play --clock --loop` of a
short bag (made by log_to_rosbag from MRPT's SENA rawlog, a Debian dependency) sends time
backwards at every loop. The nodelet resets map and trajectory with a warning (diagnostics
`time resets`), keeps running, and maps each loop again."""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest
from nav_msgs.msg import OccupancyGrid

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import PLAY, Diagnostics, known_cells, log_to_bag, wait_for  # noqa: E402

MRPT_RAWLOG = "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog"


class LoopingBag(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(MRPT_RAWLOG):
            self.skipTest("MRPT data set absent: %s (Debian package mrpt-common)" % MRPT_RAWLOG)
        rospy.init_node("check_looping_bag")
        self.tmp = tempfile.mkdtemp(prefix="fuzzy_slam_loop_")
        self.diag = Diagnostics()
        self.known = []
        rospy.Subscriber("/map", OccupancyGrid, lambda m: self.known.append(known_cells(m)))

    def tearDown(self):
        shutil.rmtree(getattr(self, "tmp", ""), ignore_errors=True)

    def test_time_going_backwards_resets_and_mapping_goes_on(self):
        bag = os.path.join(self.tmp, "sena.bag")
        r = log_to_bag(MRPT_RAWLOG, bag, "--max-scans", "40")
        self.assertEqual(r.returncode, 0, r.stdout)
        rospy.wait_for_service("/fuzzy_slam/pause", timeout=60)
        play = subprocess.Popen(PLAY + ["--loop", "-r", "4", bag],
                                stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        try:
            self.diag.wait_number("scan input", "time resets", lambda v: v >= 2, timeout=120)
            # Still mapping after the resets: a map with known cells comes after them.
            del self.known[:]
            wait_for(lambda: self.known and self.known[-1] > 0, 60, "a map after the resets")
            placed = self.diag.number("mapping", "scans placed")
            self.diag.wait_number("mapping", "scans placed", lambda v: v > placed, timeout=60)
        finally:
            play.send_signal(signal.SIGINT)
            play.wait(timeout=30)


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_looping_bag", LoopingBag, sys.argv)
