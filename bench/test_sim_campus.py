#!/usr/bin/python3
"""Unit tests of the simulated campus (scripts/fuzzy_slam_sim: campus world, SICK LMS model, its
route) and of bench/sim_campus.py's log, and that the corridor worlds the tests and rostests use
are unchanged (run: /usr/bin/python3 bench/test_sim_campus.py; test/test_bench_scorer.cpp runs it
in the gtest suite)."""
import hashlib
import math
import os
import sys
import unittest

import numpy as np

BENCH = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, BENCH)
sys.path.insert(0, os.path.join(BENCH, '..', 'scripts'))
import score  # noqa: E402
import sim_campus  # noqa: E402
import sim_log  # noqa: E402
from fuzzy_slam_sim.laser_model import SickSpec, render_sick_sweep, sick_beam_angles  # noqa: E402
from fuzzy_slam_sim.simulation import SimParams, Simulation  # noqa: E402
from fuzzy_slam_sim.world import CAMPUS_PAVILION, CAMPUS_ROADS_X, CAMPUS_ROADS_Y, WORLDS, campus_world  # noqa: E402

# sha256 of the corridor worlds' geometry and of their first 60 sweeps and odometry poses at seed 1,
# taken from the simulator before the campus was added (commit aa84067).
CORRIDOR_DIGESTS = {
    'corridor_loop': ('ec02e3150a18071bad9717acc57269083432a31f39a7ecc7bc0ead6f147cc928',
                      '2098bfeb4761284b25b54275ca3a28c0cf79f80e322fea609dbe27ff64f00e3c'),
    'corridor_bay': ('ff35d42eab2213a5eeb79bbb11f2349e0a98453d05069c50a61262e4a81e85f4',
                     '4c90ecc70451f0f85d5e8c24184f6fa1ad22cf6b763b6a37f4ee1ade66a82576'),
}


def corridor_digests(name):
    world = WORLDS[name]()
    geometry = hashlib.sha256(world.segments.tobytes() + world.circles.tobytes()).hexdigest()
    sim, h, n = Simulation(SimParams(world=name, seed=1)), hashlib.sha256(), 0
    while n < 60:
        state = sim.tick()
        if not sim.sweep_due:
            continue
        h.update(sim.render(state.true_pose).astype(np.int64).tobytes())
        h.update(np.array(state.odom_pose).tobytes())
        n += 1
    return geometry, h.hexdigest()


class CorridorWorldsUnchangedTest(unittest.TestCase):
    def test_geometry_sweeps_and_odometry_as_before(self):
        for name, expected in CORRIDOR_DIGESTS.items():
            self.assertEqual(corridor_digests(name), expected, name)


class SickModelTest(unittest.TestCase):
    def setUp(self):
        self.world = campus_world()

    def test_beams_right_to_left_over_180_degrees(self):
        for beams, step in ((361, 0.5), (181, 1.0)):
            a = sick_beam_angles(SickSpec(beams=beams))
            self.assertEqual(len(a), beams)
            self.assertAlmostEqual(a[0], -math.pi / 2)
            self.assertAlmostEqual(a[-1], math.pi / 2)
            np.testing.assert_allclose(np.diff(a), math.radians(step))

    def test_known_wall_range_noise_and_no_return_value(self):
        # 5 m south of the pavilion's south wall (y = 55), facing it: the middle beam reads 5 m.
        x, y = 0.5 * (CAMPUS_PAVILION[0] + CAMPUS_PAVILION[2]), CAMPUS_PAVILION[1] - 5.0
        spec = SickSpec()
        rng = np.random.default_rng(3)
        sweeps = np.array([render_sick_sweep(self.world, (x, y, math.pi / 2), rng, spec) for _ in range(300)])
        middle = sweeps[:, spec.beams // 2]
        hits = middle[middle != spec.no_return]
        self.assertGreater(len(hits), 290)
        self.assertAlmostEqual(float(np.mean(hits)), 5.0, delta=0.003)
        self.assertGreater(float(np.std(hits)), 0.005)  # there is noise, about a centimetre
        self.assertLess(float(np.std(hits)), 0.02)
        # Every reading is a range below 80 m or the no-return value; the beams that leave the
        # campus (the rightmost: east, out over the square and beyond) find nothing.
        valid = sweeps != spec.no_return
        self.assertTrue(((sweeps > 0) & (sweeps < spec.max_range))[valid].all())
        exact, _ = self.world.cast((x, y), sick_beam_angles(spec) + math.pi / 2, spec.max_range)
        self.assertFalse(valid[:, ~np.isfinite(exact)].any())
        self.assertGreater(np.mean(~np.isfinite(exact)), 0.2)


class CampusRouteTest(unittest.TestCase):
    def test_route_closes_revisits_and_keeps_clear(self):
        sim = Simulation(sim_campus.campus_params(seed=1))
        route, world = sim.route, sim.world
        self.assertGreater(route.length, 1500.0)
        self.assertLess(route.length, 3000.0)
        np.testing.assert_allclose(route.pose_at(route.lap_length), (20.0, 0.0, 0.0), atol=1e-9)
        s = np.arange(0.0, route.length, 0.5)
        poses = np.array([route.pose_at(v) for v in s])
        self.assertLess(np.abs(np.diff(poses[:, :2], axis=0)).max(), 0.501)
        # Two loops: the crossing (260, 120) passed twice, some 500 m apart, and the start.
        near = np.hypot(poses[:, 0] - 260.0, poses[:, 1] - 120.0) < 1.0
        visits = s[near]
        self.assertGreater(visits.max() - visits.min(), 400.0)
        back = s[(np.hypot(poses[:, 0] - 20.0, poses[:, 1]) < 1.0) & (s > 100.0)]
        self.assertGreater(len(back), 0)
        angles = np.linspace(-math.pi, math.pi, 36, endpoint=False)
        for x, y, _ in poses[::20]:
            r, _ = world.cast((x, y), angles, 3.0)
            self.assertGreater(r.min(), 2.5, 'too close to something at (%.1f, %.1f)' % (x, y))


    def test_roads_are_clear_to_their_half_width(self):
        world = campus_world()
        widths = [2 * hw for _, hw in CAMPUS_ROADS_X + CAMPUS_ROADS_Y]
        self.assertGreaterEqual(min(widths), 8.0)
        self.assertLessEqual(max(widths), 20.0)
        across = np.array([0.0, math.pi])
        for rx, hw in CAMPUS_ROADS_X:
            for y in np.arange(0.0, 240.1, 2.0):
                r, _ = world.cast((rx, y), across, hw)
                self.assertTrue(np.isinf(r).all(), 'road x = %g blocked at y = %g' % (rx, y))
        for ry, hw in CAMPUS_ROADS_Y:
            for x in np.arange(0.0, 390.1, 2.0):
                r, _ = world.cast((x, ry), across + math.pi / 2, hw)
                self.assertTrue(np.isinf(r).all(), 'road y = %g blocked at x = %g' % (ry, x))


class CampusLogTest(unittest.TestCase):
    def test_log_header_lines_poses_and_seed(self):
        with sim_log.written_log('sim_campus.py', ['--seed', '2', '--beams', '181']) as log:
            prefix, params, flaser, odom_lines = log
            self.assertEqual(params['laser_front_laser_resolution'], '1')
            self.assertEqual(params['laser_front_laser_fov'], '180')
            self.assertEqual(params['robot_frontlaser_offset'], '0.2')
            self.assertEqual(len(flaser), odom_lines)
            self.assertGreater(len(flaser), 2000)
            self.assertLess(len(flaser), 4000)
            ranges = np.array([[float(v) for v in t[2:2 + 181]] for t in flaser[::50]])
            self.assertTrue(all(int(t[1]) == 181 and len(t) == 181 + 11 for t in flaser))
            self.assertTrue(((ranges == 81.91) | (ranges < 80.0)).all())
            self.assertGreater((ranges == 81.91).mean(), 0.1)
            gt, odom_tum = score.load(prefix + '.gt.tum'), score.load(prefix + '.odom.tum')
            self.assertEqual(len(gt), len(flaser))
            # The FLASER laser pose is the odometry's, 5 Hz; the truth starts where it does.
            np.testing.assert_allclose([float(v) for v in flaser[0][2 + 181:5 + 181]], odom_tum[0, 1:4], atol=1e-5)
            np.testing.assert_allclose(np.diff(gt[:, 0]), 0.2, atol=1e-6)
            np.testing.assert_allclose(gt[0, 1:4], (20.2, 0.0, 0.0), atol=1e-9)
            drift = score.score(odom_tum, gt)['ate_rmse']
            self.assertGreater(drift, 2.0)  # the odometry drifts by metres over the route
            self.assertLess(drift, 100.0)


if __name__ == '__main__':
    unittest.main()
