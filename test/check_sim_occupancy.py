#!/usr/bin/python3
"""rostest checker: an obstacle seen only from afar is occupied in /map. The simulated robot
drives the south corridor of the world `corridor_bay` once, past a box standing 2.5 m off its
path in a bay (the URG-04LX's K(rho) of eq. 4 is about 0.3 there); once the robot is 2.5 m
past it, the box's front face must be occupied in /map, the floor between robot and box free."""

import math
import os
import sys
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from fuzzy_slam_rostest import SimScanSource, wait_for  # noqa: E402
from fuzzy_slam_sim.world import BAY_BOX  # noqa: E402


def cell_value(grid, x, y):
    """The cell holding the map-frame point (x, y); None outside the grid."""
    res = grid.info.resolution
    cx = int(math.floor((x - grid.info.origin.position.x) / res))
    cy = int(math.floor((y - grid.info.origin.position.y) / res))
    if not (0 <= cx < grid.info.width and 0 <= cy < grid.info.height):
        return None
    return grid.data[cy * grid.info.width + cx]


def occupied_within_one_cell(grid, x, y):
    res = grid.info.resolution
    return any(cell_value(grid, x + dx * res, y + dy * res) == 100
               for dx in (-1, 0, 1) for dy in (-1, 0, 1))


def compose(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return -c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2]


def yaw_of(q):
    return 2.0 * math.atan2(q.z, q.w)


def distance_to_box(x, y):
    x0, y0, x1, y1 = BAY_BOX
    return math.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1))


class SimOccupancy(unittest.TestCase):
    def setUp(self):
        rospy.init_node("check_sim_occupancy")
        self.lock = threading.Lock()
        self.grid = None
        rospy.Subscriber("/map", OccupancyGrid, self._map_cb, queue_size=2)
        self.poses = []
        rospy.Subscriber("/pose", PoseWithCovarianceStamped, self._pose_cb, queue_size=100)
        self.source = SimScanSource(speedup=2.0, world="corridor_bay")

    def tearDown(self):
        self.source.stop()

    def _map_cb(self, msg):
        with self.lock:
            self.grid = msg

    def _pose_cb(self, msg):
        with self.lock:
            self.poses.append(msg)

    def world_to_map(self):
        """The world -> map transform by the nodelet's latest pose of a scan and that scan's
        true pose (the map frame is the first mapped scan's base pose, wherever the robot was
        by then)."""
        with self.lock:
            poses = list(self.poses)
        for m in reversed(poses):
            truth = self.source.truth.get(m.header.stamp.to_nsec())
            if truth is not None:
                p = m.pose.pose
                return compose((p.position.x, p.position.y, yaw_of(p.orientation)), inverse(truth))
        raise AssertionError("no /pose of a scan with a known true pose")

    def test_box_seen_from_afar_is_occupied(self):
        x0, y0, x1, y1 = BAY_BOX
        # Driven on until the robot is 2.5 m past the box, then the next two maps.
        wait_for(lambda: self.source.last_tick and self.source.last_tick[1][0] > x1 + 2.5, 120,
                 "the robot to pass the box")
        with self.lock:
            self.grid = None
        wait_for(lambda: self.grid, 30, "a /map after passing the box")
        with self.lock:
            self.grid = None
        grid = wait_for(lambda: self.grid, 30, "a second /map after passing the box")

        # The robot never came nearer than 2.3 m (its laser 0.145 m ahead of the base).
        nearest = min(distance_to_box(p[0] + 0.145 * math.cos(p[2]), p[1] + 0.145 * math.sin(p[2]))
                      for p in self.source.truth.values())
        self.assertGreater(nearest, 2.3, "the robot came %.2f m near the box" % nearest)
        self.assertLess(nearest, 3.0, "the robot came only %.2f m near the box" % nearest)

        # The front face (y = y1, facing the corridor): every cell along it occupied within a
        # cell, where the map has it.
        to_map = self.world_to_map()
        here = lambda x, y: compose(to_map, (x, y, 0.0))[:2]  # noqa: E731
        res = grid.info.resolution
        face = [here(x0 + (i + 0.5) * res, y1) for i in range(int(round((x1 - x0) / res)))]
        hit = [p for p in face if occupied_within_one_cell(grid, *p)]
        self.assertGreaterEqual(len(hit), len(face) - 1,
                                "front face cells occupied: %d of %d" % (len(hit), len(face)))
        # The floor between the corridor and the box was seen through: free.
        floor = [cell_value(grid, *here(x, y)) for x in (x0 + 0.1, 0.5 * (x0 + x1), x1 - 0.1)
                 for y in (-1.5, -2.0)]
        self.assertEqual(floor, [0] * len(floor), "floor in front of the box: %s" % floor)


if __name__ == "__main__":
    rostest.rosrun("fuzzy_slam", "check_sim_occupancy", SimOccupancy)
