#!/usr/bin/python3
"""Unit tests of the simulated infinite-corridor (scripts/fuzzy_slam_sim's corridor building and
bench/sim_corridors.py's log) (run: /usr/bin/python3 bench/test_sim_corridors.py; test/test_bench_scorer.cpp
runs it in the gtest suite)."""
import math
import os
import sys
import unittest

import numpy as np

BENCH = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, BENCH)
sys.path.insert(0, os.path.join(BENCH, '..', 'scripts'))
import score  # noqa: E402
import sim_corridors  # noqa: E402
import sim_log  # noqa: E402
from fuzzy_slam_sim.simulation import Simulation  # noqa: E402
from fuzzy_slam_sim.world import corridor_building_world  # noqa: E402


class CorridorBuildingTest(unittest.TestCase):
    def test_corridor_clear_to_its_width_walls_beyond(self):
        for width in (1.8, 2.4, 3.5):
            world = corridor_building_world(width=width)
            sx, sy = 240.0, 160.0
            across = np.array([math.pi / 2, -math.pi / 2])
            walls = []
            for x in np.arange(5.0, sx - 5.0, 1.0):  # the south leg, centre line y = 0
                r, _ = world.cast((x, 0.0), across, 30.0)
                self.assertTrue((r >= 0.5 * width - 1e-9).all(), 'blocked at x = %g' % x)
                walls.append(np.isclose(r, 0.5 * width).all())
            # Mostly plain wall on both sides, but not everywhere: recesses and side corridors.
            self.assertGreater(np.mean(walls), 0.6)
            self.assertLess(np.mean(walls), 0.97)
            # The east leg (x = sx), across it: the same width.
            r, _ = world.cast((sx, 0.5 * sy), np.array([0.0, math.pi]), 30.0)
            self.assertGreaterEqual(r.min(), 0.5 * width - 1e-9)

    def test_layout_fixed_feature_density_and_pillars(self):
        a, b = corridor_building_world(), corridor_building_world()
        np.testing.assert_array_equal(a.segments, b.segments)
        sparse = corridor_building_world(recess_spacing=40.0, stub_spacing=0.0)
        dense = corridor_building_world(recess_spacing=5.0, stub_spacing=30.0)
        self.assertLess(len(sparse.segments) * 2, len(a.segments))
        self.assertGreater(len(dense.segments), 2 * len(a.segments))
        self.assertEqual(len(a.circles), 0)
        self.assertGreater(len(corridor_building_world(pillar_spacing=10.0).circles), 60)


class CorridorLogTest(unittest.TestCase):
    def test_log_lines_ranges_truth_and_odometry(self):
        with sim_log.written_log('sim_corridors.py', ['--seed', '2', '--laps', '0.3']) as log:
            prefix, params, flaser, odom_lines = log
            stated = ('laser_front_laser_resolution', 'laser_front_laser_fov', 'robot_frontlaser_offset',
                      'robot_front_laser_max')
            self.assertEqual([params[k] for k in stated], ['1', '179', '0', '50.86'])
            self.assertEqual(len(flaser), odom_lines)
            self.assertTrue(all(int(t[1]) == 180 and len(t) == 180 + 11 for t in flaser))
            ranges = np.array([[float(v) for v in t[2:182]] for t in flaser])
            valid = ranges != sim_corridors.SICK.no_return
            self.assertTrue((ranges[valid] < sim_corridors.SICK.max_range).all())
            np.testing.assert_allclose(ranges[valid] * 100, np.rint(ranges[valid] * 100), atol=1e-6)  # whole cm
            self.assertGreater(1.0 - valid.mean(), 0.005)  # straight along the corridor: nothing within range
            self.assertLess(1.0 - valid.mean(), 0.08)
            self.assertLess(np.median(ranges[valid]), 3.0)  # the walls close by
            gt, odom = score.load(prefix + '.gt.tum'), score.load(prefix + '.odom.tum')
            self.assertEqual(len(gt), len(flaser))
            self.assertGreater(len(gt), 200)
            np.testing.assert_allclose(np.diff(gt[:, 0]), 1.0, atol=1e-6)
            np.testing.assert_allclose(gt[0, 1:4], (10.0, 0.0, 0.0), atol=1e-9)
            step = np.hypot(np.diff(gt[:, 1]), np.diff(gt[:, 2]))
            self.assertAlmostEqual(float(np.median(step)), 1.0, delta=0.01)  # 1 m per scan
            odom_step = np.hypot(np.diff(odom[:, 1]), np.diff(odom[:, 2]))
            moving = step > 0.5
            self.assertAlmostEqual(float(np.median(odom_step[moving] / step[moving])), 1.02, delta=0.003)
            np.testing.assert_allclose([float(v) for v in flaser[0][182:185]], odom[0, 1:4], atol=1e-5)

    def test_range_grid_and_bias(self):
        params = sim_corridors.corridor_params(seed=1, range_step=0.05, floor_ranges=True, range_bias=0.01)
        sim = Simulation(params)
        ranges = sim.render(sim.true_pose)
        valid = ranges != params.sick.no_return
        cm = np.rint(ranges[valid] * 100).astype(int)
        np.testing.assert_allclose(ranges[valid] * 100, cm, atol=1e-6)
        self.assertTrue((cm % 5 == 1).all())
        # Rounded down: never above the exact range plus the bias and the noise.
        exact, _ = sim.world.cast(sim.true_pose[:2], np.linspace(-math.pi / 2, math.pi / 2, 180) * 179 / 180,
                                  params.sick.max_range)
        ok = valid & np.isfinite(exact)
        self.assertLess(float(np.mean(ranges[ok] - exact[ok])), 0.0)


if __name__ == '__main__':
    unittest.main()
