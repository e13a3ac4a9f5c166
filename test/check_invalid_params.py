#!/usr/bin/python3
"""rostest checker: invalid parameters stop the fuzzy_slam nodelet at start-up with a
message naming the parameter, both as the standalone fuzzy_slam_node (exit code 1) and
when loaded into a running nodelet manager (the load fails, the manager lives on)."""

import os
import subprocess
import sys
import unittest

import rosnode
import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import find_executable  # noqa: E402

# (private parameters, text the error must contain)
CASES = [
    ({"input_mode": "serial"}, "input_mode"),
    ({"mapper/motion_model": "teleport"}, "motion_model"),
    ({"map_update_interval": "fast"}, "map_update_interval must be a number"),
    ({"map_update_interval": -1.0}, "map_update_interval"),
    # A mapper parameter: its group/name, the value, the range with its unit.
    ({"registration/window_xy": -0.1},
     "parameter 'registration/window_xy': -0.1 is out of range (0, inf) m"),
    ({"loop_closure/window_xy": 0}, "parameter 'loop_closure/window_xy'"),
    ({"cuckoo/nests": 2.5}, "parameter 'cuckoo/nests': '2.5' is not an integer"),
    ({"mapper/motion_model": "commanded_velocity"}, "is not one of odometry, cmd_vel"),
    ({"cuckoo/max_evaluations": 10}, "is below cuckoo/nests"),
    ({"sensor/profile": "lidar9000"}, "sensor/profile"),
    ({"odom_frame": ""}, "odom_frame"),  # odometry motion model without an odom frame
    ({"occupancy/free_thresh": 0.8, "occupancy/occupied_thresh": 0.6}, "occupancy/free_thresh"),
    ({"occupied_threshold": 0.65}, "occupancy/occupied_thresh"),  # the old name says the new one
    ({"base_frame": "/base_link"}, "base_frame"),
    ({"input_mode": "driver", "ip_port": 70000}, "ip_port"),
]


class InvalidParams(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_invalid_params")
        cls.node = find_executable("fuzzy_slam_node")

    def run_node(self, name, params, cmd):
        for key, value in params.items():
            rospy.set_param("/%s/%s" % (name, key), value)
        try:
            return subprocess.run(cmd + ["__name:=" + name], stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, timeout=60,
                                  universal_newlines=True)
        finally:
            rospy.delete_param("/" + name)

    def test_standalone_node_refuses_to_start(self):
        for i, (params, expected) in enumerate(CASES):
            with self.subTest(params=params):
                r = self.run_node("bad_node_%d" % i, params, [self.node])
                self.assertEqual(r.returncode, 1, r.stdout)
                self.assertIn("invalid parameters", r.stdout)
                self.assertIn(expected, r.stdout)

    def test_nodelet_load_fails_and_the_manager_survives(self):
        nodelet = "/usr/lib/nodelet/nodelet"
        if not os.path.exists(nodelet):
            import roslib.packages
            nodelet = roslib.packages.find_node("nodelet", "nodelet")[0]
        for i, (params, expected) in enumerate(CASES[:3]):
            with self.subTest(params=params):
                r = self.run_node("bad_nodelet_%d" % i, params,
                                  [nodelet, "load", "fuzzy_slam/FuzzySlamNodelet", "manager"])
                self.assertNotEqual(r.returncode, 0, r.stdout)
                self.assertIn("Failed to load nodelet", r.stdout)
        self.assertTrue(rosnode.rosnode_ping("/manager", max_count=1), "the manager died")

    def test_unknown_parameter_is_reported_but_not_fatal(self):
        # A typo must be visible: the node logs an error naming it and starts (then we stop
        # it); in a mapper group too.
        rospy.set_param("/typo_node/odom_fame", "odom")
        rospy.set_param("/typo_node/registration/windw_xy", 0.2)
        try:
            p = subprocess.Popen([self.node, "__name:=typo_node"], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, universal_newlines=True)
            rospy.wait_for_service("/typo_node/pause", timeout=60)
            p.terminate()
            out, _ = p.communicate(timeout=30)
        finally:
            rospy.delete_param("/typo_node")
        for name in ("/typo_node/odom_fame", "/typo_node/registration/windw_xy"):
            self.assertRegex(out, r"ERROR.*parameter %s is not a fuzzy_slam parameter" % name)


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_invalid_params", InvalidParams, sys.argv)
