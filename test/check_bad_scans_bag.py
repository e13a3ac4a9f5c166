#!/usr/bin/python3
"""rostest checker, issue 18 item 4: one validation for every input path. A bag of the
simulated robot (a URG-04LX's LaserScans, odometry on /tf) with ten malformed scans
(angle_increment 0 or NaN, a wrong range count, inverted range limits) is mapped by
fuzzy_slam_offline and played with /clock into the nodelet: both reject the same ten scans
for the same reasons, and count them as rejected scans, not registration failures. The bag's
scans are numbered (header.seq) with a jump of LOST after scan SEQ_JUMP, as a queue that dropped
scans on the way leaves them: the nodelet counts exactly LOST scans lost."""

import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import rosbag
import rospy
import rostest
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import PLAY, Diagnostics, beam_angles, find_executable  # noqa: E402
from fuzzy_slam_rostest import _transform as transform  # noqa: E402
from fuzzy_slam_sim.simulation import SimParams, Simulation  # noqa: E402

SCANS = 100
BAD = range(40, 50)  # scan indices spoilt
T0 = 1000.0  # bag time of the simulation's start
SEQ_JUMP, LOST = 70, 3  # header.seq skips LOST numbers before scan SEQ_JUMP


def spoil(i, m):
    """Scan i of the bad ones: four kinds of malformed geometry."""
    kind = (i - BAD[0]) % 4
    if kind == 0:
        m.angle_increment = 0.0
    elif kind == 1:
        m.angle_increment = float("nan")
    elif kind == 2:
        m.ranges = m.ranges[:100]
    else:
        m.range_min, m.range_max = m.range_max, m.range_min


def write_bag(path):
    """The simulated robot's first SCANS scans, as a robot's bag would hold them."""
    sim = Simulation(SimParams(seed=3))
    angles = beam_angles(sim.spec)
    with rosbag.Bag(path, "w") as bag:
        start = rospy.Time.from_sec(T0)
        bag.write("/tf_static", TFMessage([transform(start, "base_link", "laser",
                                                     sim.params.laser_mount)]), start)
        scans = 0
        while scans < SCANS:
            state = sim.tick()
            stamp = rospy.Time.from_sec(T0 + state.sim_time)
            bag.write("/tf", TFMessage([transform(stamp, "odom", "base_link", state.odom_pose)]),
                      stamp)
            if not sim.sweep_due:
                continue
            m = LaserScan()
            m.header.stamp = stamp
            m.header.frame_id = "laser"
            m.header.seq = scans + (LOST if scans >= SEQ_JUMP else 0)
            m.angle_min, m.angle_max = float(angles[0]), float(angles[-1])
            m.angle_increment = 2.0 * math.pi / sim.spec.ares
            m.range_min, m.range_max = 0.02, 5.6
            m.scan_time = 0.1
            m.ranges = [r / 1000.0 for r in sim.render(state.true_pose)]
            if scans in BAD:
                spoil(scans, m)
            bag.write("/scan", m, stamp)
            scans += 1


class BadScansBag(unittest.TestCase):
    def setUp(self):
        rospy.init_node("check_bad_scans_bag")
        self.tmp = tempfile.mkdtemp(prefix="fuzzy_slam_bad_scans_")
        self.diag = Diagnostics()

    def tearDown(self):
        shutil.rmtree(getattr(self, "tmp", ""), ignore_errors=True)

    def test_offline_and_nodelet_reject_the_same_scans(self):
        bag = os.path.join(self.tmp, "bad_scans.bag")
        write_bag(bag)

        out = os.path.join(self.tmp, "offline")
        run = subprocess.run([find_executable("fuzzy_slam_offline"), "--input", bag, "--output",
                              out, "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             universal_newlines=True, timeout=600)
        self.assertEqual(run.returncode, 0, run.stdout)
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        # Offline: message N of the bag rejected, with its reason.
        offline = {int(n): why for n, why in
                   re.findall(r"bad_scans\.bag:(\d+): scan rejected: (.*)", run.stdout)}
        self.assertEqual(sorted(offline), [i + 1 for i in BAD], run.stdout)
        self.assertEqual(summary["scans_rejected"], len(BAD), summary)
        self.assertEqual(sum(summary["rejected_reasons"].values()), len(BAD), summary)
        for what in ("angle_increment is zero", "scan angles are not finite",
                     "wrong range count", "are not a valid interval"):
            self.assertTrue(any(what in why for why in offline.values()), (what, offline))
        self.assertLess(summary["registration_failures"], 5, summary)
        self.assertEqual(summary["sensor_profile"], "urg04lx", summary)

        rospy.wait_for_service("/fuzzy_slam/pause", timeout=60)
        # Up to the last bad scan, so that the nodelet's last problem is its reason ...
        cut = "%.3f" % (0.1 * (BAD[-1] + 1) + 0.05)
        play = subprocess.run(PLAY + ["-r", "2", "-u", cut, bag], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, universal_newlines=True, timeout=600)
        self.assertEqual(play.returncode, 0, play.stdout)
        self.diag.wait_number("scan input", "scans rejected (malformed)",
                              lambda v: v >= len(BAD), timeout=120)
        self.diag.wait_fresh()
        self.assertEqual(self.diag.number("scan input", "scans rejected (malformed)"), len(BAD))
        self.assertEqual(self.diag.value("scan input", "last problem"), offline[BAD[-1] + 1])
        self.assertEqual(self.diag.number("scan input", "scans lost (header.seq gaps)"), 0)
        # ... then the rest, time going on.
        play = subprocess.run(PLAY + ["-r", "2", "-s", cut, bag], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, universal_newlines=True, timeout=600)
        self.assertEqual(play.returncode, 0, play.stdout)
        self.diag.wait_number("mapping", "scans placed",
                              lambda v: v >= SCANS - len(BAD) - 5, timeout=120)
        self.diag.wait_fresh()
        self.assertEqual(self.diag.number("scan input", "scans rejected (malformed)"), len(BAD))
        self.assertEqual(self.diag.number("scan input", "scans lost (header.seq gaps)"), LOST)
        placed = self.diag.number("mapping", "scans placed")
        print("offline: %d rejected, %d used, %d registration failures; nodelet: %d rejected, "
              "%d placed" % (summary["scans_rejected"], summary["scans_used"],
                             summary["registration_failures"],
                             self.diag.number("scan input", "scans rejected (malformed)"), placed))


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_bad_scans_bag", BadScansBag, sys.argv)
