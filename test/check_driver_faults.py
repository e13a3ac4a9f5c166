#!/usr/bin/python3
"""rostest checker, issue 18 item 5: driver mode (fuzzy_slam_node driving MRPT's CHokuyoURG
against the virtual URG-04LX) with a setup that cannot map, said on /diagnostics.

  sim_time    /use_sim_time is true (left by a bag replay) and nothing publishes /clock: the
              scans are stamped 0. `scan input` goes ERROR naming the cause and the fix.
  no_laser_tf the laser mount is to come from tf and nobody publishes base_link -> laser:
              `scan input` goes WARN naming the missing transform.

The case is the first argument (the .test file's args)."""

import os
import socket
import subprocess
import sys
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import PACKAGE_DIR, Diagnostics, find_executable, wait_for  # noqa: E402

INPUT = "scan input"
CASES = ("sim_time", "no_laser_tf")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class DriverFaults(unittest.TestCase):
    case = None

    @classmethod
    def setUpClass(cls):
        # Waits below are on the wall clock: under /use_sim_time with no /clock rospy's
        # time stands still too.
        rospy.init_node("check_driver_faults")
        cls.diag = Diagnostics()
        port = free_port()
        cls.emulator = subprocess.Popen(
            [sys.executable, os.path.join(PACKAGE_DIR, "scripts", "urg_emulator.py"), "--tcp",
             str(port), "--source", "sim"], stdout=subprocess.PIPE, universal_newlines=True)
        assert "READY" in cls.emulator.stdout.readline()
        params = {"input_mode": "driver", "ip_address": "127.0.0.1", "ip_port": port,
                  "odom_frame": "", "mapper/motion_model": "constant_velocity",
                  "laser_pose_from_tf": cls.case == "no_laser_tf"}
        for k, v in params.items():
            rospy.set_param("/fuzzy_slam/" + k, v)
        cls.node = subprocess.Popen([find_executable("fuzzy_slam_node"), "__name:=fuzzy_slam"])

    @classmethod
    def tearDownClass(cls):
        for p in (cls.node, cls.emulator):
            p.terminate()
            p.wait(timeout=30)

    def input_status(self, level):
        def at_level():
            with self.diag.lock:
                s = self.diag.status.get(INPUT)
            return s if s is not None and s[0] == level else None
        return wait_for(at_level, 60, "diagnostics '%s' at level %d" % (INPUT, level))

    def test_the_fault_is_on_diagnostics_with_what_to_do(self):
        self.assertEqual(rospy.get_param("/use_sim_time", False), self.case == "sim_time")
        if self.case == "sim_time":
            level, message, values = self.input_status(DiagnosticStatus.ERROR)
            self.assertIn("/use_sim_time", message)
            self.assertIn("/clock", message)
            self.assertIn("rosparam set /use_sim_time false", message)
            self.assertEqual(values["clock problem"], message)
        else:
            level, message, values = self.input_status(DiagnosticStatus.WARN)
            self.assertIn("no laser pose base_link -> laser", message)
            self.assertGreater(float(values["consecutive scans skipped (tf)"]), 0)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a in CASES]
    assert len(args) == 1, "give one case of %s" % (CASES,)
    DriverFaults.case = args[0]
    rostest.rosrun("fuzzy_slam", "check_driver_faults_" + args[0], DriverFaults,
                   [a for a in sys.argv if a not in CASES])
