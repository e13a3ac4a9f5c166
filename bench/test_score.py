#!/usr/bin/python3
"""Unit tests of bench/score.py (run: /usr/bin/python3 -m unittest bench/test_score.py;
test/test_bench_scorer.cpp runs them in the gtest suite)."""
import math
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_loops  # noqa: E402
import compare_deviations  # noqa: E402
import error_structure  # noqa: E402
import score  # noqa: E402


def loop_trajectory(n=2000):
    """A closed 'stadium' path of about 60 m with turns both ways."""
    t = np.linspace(0.0, 1.0, n)
    a = 2 * np.pi * t
    x = 10 * np.cos(a) + 2 * np.cos(3 * a)
    y = 6 * np.sin(a) - 1.5 * np.sin(2 * a)
    th = np.arctan2(np.gradient(y), np.gradient(x))
    return np.column_stack([100.0 + 0.1 * np.arange(n), x, y, th])


class ScoreTest(unittest.TestCase):
    def test_itself_and_rigidly_moved_copy_score_zero(self):
        ref = loop_trajectory()
        moved = ref.copy()
        moved[:, 1:4] = score.compose(np.broadcast_to([5.0, -3.0, 2.0], ref[:, 1:4].shape), ref[:, 1:4])
        for est in (ref, moved):
            s = score.score(est, ref)
            self.assertLess(s['ate_rmse'], 1e-9)
            for d in ('1', '5'):
                self.assertLess(s['rpe_%sm_trans' % d], 1e-9)
                self.assertLess(s['rpe_%sm_rot_deg' % d], 1e-7)
        # The alignment found is the inverse of the motion applied.
        s = score.score(moved, ref)
        self.assertAlmostEqual(s['alignment'][2], -2.0, places=9)

    def test_self_check_entry_point(self):
        with tempfile.NamedTemporaryFile('w', suffix='.tum', delete=False) as f:
            for t, x, y, th in loop_trajectory(500):
                f.write('%.6f %.9f %.9f 0 0 0 %.12f %.12f\n' % (t, x, y, math.sin(th / 2), math.cos(th / 2)))
        try:
            self.assertTrue(score.self_check(f.name))
        finally:
            os.unlink(f.name)

    def test_scale_error_shows_in_rpe(self):
        ref = loop_trajectory()
        est = ref.copy()
        est[:, 1:3] *= 1.02  # 2 % too long everywhere
        s = score.score(est, ref)
        self.assertAlmostEqual(s['rpe_1m_trans'], 0.02, delta=0.002)
        self.assertAlmostEqual(s['rpe_5m_trans'], 0.10, delta=0.01)
        self.assertLess(s['rpe_1m_rot_deg'], 0.01)
        self.assertGreater(s['ate_rmse'], 0.05)

    def test_position_noise_gives_its_rmse(self):
        rng = np.random.default_rng(3)
        ref = loop_trajectory(5000)
        est = ref.copy()
        sigma = 0.05
        est[:, 1:3] += rng.normal(0, sigma, (len(ref), 2))
        s = score.score(est, ref)
        self.assertAlmostEqual(s['ate_rmse'], sigma * math.sqrt(2), delta=0.1 * sigma)

    def test_heading_error_shows_in_rpe_rotation(self):
        ref = loop_trajectory()
        est = ref.copy()
        # A gyro drifting by 1 deg per 100 poses: relative rotations err.
        est[:, 3] = score.wrap(est[:, 3] + np.radians(0.01) * np.arange(len(ref)))
        s = score.score(est, ref)
        self.assertGreater(s['rpe_5m_rot_deg'], s['rpe_1m_rot_deg'])
        self.assertGreater(s['rpe_1m_rot_deg'], 0.01)

    def test_matching_by_timestamp(self):
        ref = loop_trajectory()
        est = ref[::3].copy()
        est[:, 0] += 0.005  # within the default 0.02 s
        s = score.score(est, ref)
        self.assertEqual(s['matched'], len(est))
        self.assertLess(s['ate_rmse'], 1e-9)
        late = est.copy()
        late[:, 0] += 0.5
        with self.assertRaises(ValueError):
            score.score(late[:1], ref)

    def test_reference_offset(self):
        # Laser 0.2 m ahead of a base: the laser trajectory scores zero only
        # against base (+) (0.2, 0, 0).
        base = loop_trajectory()
        laser = base.copy()
        laser[:, 1:4] = score.compose(base[:, 1:4], np.array([0.2, 0.0, 0.0]))
        self.assertLess(score.score(laser, base, ref_offset=[0.2, 0, 0])['ate_rmse'], 1e-9)
        self.assertGreater(score.score(laser, base)['ate_rmse'], 0.01)


class CheckLoopsTest(unittest.TestCase):
    """bench/check_loops.py: a loop edge judged by its anchors and by the submaps' content."""

    def write(self, d, name, text):
        path = os.path.join(d, name)
        with open(path, 'w') as f:
            f.write(text)
        return path

    def test_misregistered_anchor_counts_only_by_anchors_and_a_wrong_match_by_both(self):
        ref = loop_trajectory(400)
        run = ref.copy()
        # Two submaps of 20 scans: 0..19 and 200..219. The run is the reference,
        # except that the first scan of submap 1 is 6 deg off inside its submap.
        run[200, 3] += math.radians(6.0)
        header = ('stamp,query_submap,target_submap,accepted,score,overlap,second_score,predicted_x,'
                  'predicted_y,predicted_theta,found_x,found_y,found_theta,correction_m,'
                  'query_anchor_stamp,target_anchor_stamp,edge_x,edge_y,edge_theta,reason\n')

        def loops(edge):
            return header + '0,1,0,1,0.8,0.5,0,0,0,0,0,0,0,0,%.6f,%.6f,%.6f,%.6f,%.6f,accepted\n' % (
                ref[200, 0], ref[0, 0], edge[0], edge[1], edge[2])
        with tempfile.TemporaryDirectory() as d:
            sub = self.write(d, 'submaps.csv', 'submap,first_stamp,last_stamp,scans\n'
                             '0,%.6f,%.6f,20\n1,%.6f,%.6f,20\n' % (ref[0, 0], ref[19, 0], ref[200, 0], ref[219, 0]))
            frames = check_loops.content_frames(sub, run, ref)
            # The edge a right match of the content gives: between the run's anchors.
            right = score.between(run[0, 1:4], run[200, 1:4])
            path = self.write(d, 'right.csv', loops(right))
            self.assertEqual(check_loops.check(path, ref, verbose=False)[1], 1)
            self.assertEqual(check_loops.check(path, ref, verbose=False, frames=frames)[1], 0)
            # The content placed 0.5 m off: wrong either way.
            wrong = score.compose(right, np.array([0.5, 0.0, 0.0]))
            path = self.write(d, 'wrong.csv', loops(wrong))
            self.assertEqual(check_loops.check(path, ref, verbose=False)[1], 1)
            self.assertEqual(check_loops.check(path, ref, verbose=False, frames=frames)[1], 1)


class CompareDeviationsTest(unittest.TestCase):
    def noisy(self, ref, rng, sxy, sth):
        out = ref.copy()
        out[:, 1:3] += rng.normal(0.0, sxy, (len(ref), 2))
        out[:, 3] += rng.normal(0.0, sth, len(ref))
        return out

    def test_independent_errors_do_not_correlate_and_have_no_common_part(self):
        rng = np.random.default_rng(1)
        ref = loop_trajectory()
        r = compare_deviations.compare(ref, self.noisy(ref, rng, 0.02, 0.005), self.noisy(ref, rng, 0.03, 0.008))
        self.assertEqual(r['n'], len(ref))
        self.assertAlmostEqual(r['a'][0], 0.02 * math.sqrt(2), delta=0.002)
        self.assertAlmostEqual(r['b'][1], math.degrees(0.008), delta=0.03)
        for c in r['corr']:
            self.assertLess(abs(c), 0.1)
        self.assertLess(r['common'][0], 0.01)

    def test_an_error_of_the_reference_is_the_common_part(self):
        # Both methods see the truth; the reference is off by 0.025 m / 0.4 deg rms per scan.
        rng = np.random.default_rng(2)
        truth = loop_trajectory()
        ref = self.noisy(truth, rng, 0.025 / math.sqrt(2), math.radians(0.4))
        a, b = self.noisy(truth, rng, 0.01, 0.002), self.noisy(truth, rng, 0.015, 0.003)
        r = compare_deviations.compare(ref, a, b)
        for c in r['corr']:
            self.assertGreater(c, 0.6)
        self.assertAlmostEqual(r['common'][0], 0.025, delta=0.002)
        self.assertAlmostEqual(r['common'][1], 0.4, delta=0.03)

    def test_scans_missing_from_one_side_are_left_out(self):
        ref = loop_trajectory(100)
        r = compare_deviations.compare(ref, ref[::2], ref)
        self.assertEqual(r['n'], 50)
        self.assertLess(r['a'][0], 1e-12)


class ErrorStructureTest(unittest.TestCase):
    def test_a_stretch_along_one_axis_is_found_and_an_affine_fit_removes_it(self):
        ref = loop_trajectory()
        est = ref.copy()
        est[:, 2] = 1.004 * ref[:, 2]  # 0.4 % longer along y
        f = error_structure.shape_fits(est[:, 1:3], ref[:, 1:3])
        ir, d = error_structure.aligned_error(est, ref, 0.02)
        self.assertGreater(error_structure.rms(d), 0.005)  # the stretch shows in the ATE
        self.assertLess(f['affine'], 1e-9)
        self.assertAlmostEqual(f['stretch'][0], 1.004, places=9)
        self.assertAlmostEqual(f['stretch'][1], 1.0, places=9)
        self.assertLess(abs(f['axis_deg'] - 90.0), 1e-6)
        self.assertGreater(f['similarity'], 0.5 * error_structure.rms(d))  # no scale explains it

    def test_a_uniform_scale_is_the_similarity(self):
        ref = loop_trajectory()
        est = ref.copy()
        est[:, 1:3] *= 0.998
        f = error_structure.shape_fits(est[:, 1:3], ref[:, 1:3])
        self.assertAlmostEqual(f['size'], 0.998, places=9)
        self.assertLess(f['similarity'], 1e-9)

    def test_a_slow_error_stays_in_the_smoothed_part(self):
        t = np.arange(600)
        slow = np.column_stack([0.02 * np.sin(2 * np.pi * t / 600), np.zeros(600)])
        fast = np.column_stack([0.01 * (-1.0) ** t, np.zeros(600)])
        s = error_structure.smooth(slow + fast, 61)
        self.assertLess(error_structure.rms(s - slow), 0.002)


if __name__ == '__main__':
    unittest.main()
