#!/usr/bin/python3
"""Unit tests of bench/repeat_log.py (run: /usr/bin/python3 -m unittest bench/test_repeat_log.py;
test/test_bench_scorer.cpp runs them in the gtest suite)."""
import gzip
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import repeat_log  # noqa: E402
import score  # noqa: E402

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'repeat_log.py')


def square_loop(n=40):
    """Reference poses round a 6 m x 4 m rectangle, ending 0.8 m short of the start."""
    pts = []
    for s in np.linspace(0.0, 19.2, n):
        if s < 6:
            pts.append((s, 0.0, 0.0))
        elif s < 10:
            pts.append((6.0, s - 6, math.pi / 2))
        elif s < 16:
            pts.append((16 - s, 4.0, math.pi))
        else:
            pts.append((0.0, 20 - s, -math.pi / 2))
    return np.array(pts)


def chained(ref, err):
    """Odometry whose every increment is the reference's composed with the error err."""
    odom = [ref[0]]
    for a, b in zip(ref[:-1], ref[1:]):
        odom.append(score.compose(odom[-1], score.compose(score.between(a, b), err)))
    return np.array(odom)


def flaser_lines(ref, odom, t0=100.0, dt=0.5):
    lines = []
    for i, (g, o) in enumerate(zip(ref, odom)):
        ranges = ' '.join('%.2f' % (1.0 + 0.01 * ((i + j) % 50)) for j in range(5))
        t = t0 + dt * i
        lines.append(['FLASER', '5'] + ranges.split() + ['%.6f' % v for v in o] * 2 + ['%.6f' % t, 'host', '%.6f' % t])
    return lines


class RepeatLogTest(unittest.TestCase):
    def run_passes(self, ref, odom, passes=3):
        scans = flaser_lines(ref, odom)
        return scans, repeat_log.repeat(scans, ref, passes)

    def test_exact_odometry_stays_on_the_reference_in_every_pass(self):
        # Odometry without error: the joins add none, so every pass's odometry is the reference.
        ref = square_loop()
        _, rows = self.run_passes(ref, ref)
        self.assertEqual(len(rows), 3 * len(ref))
        for i, (_, g, p, _) in enumerate(rows):
            np.testing.assert_allclose(g, ref[i % len(ref)], atol=1e-12)
            e = score.between(g, p)
            # The log holds the odometry to 6 decimals.
            self.assertLess(math.hypot(e[0], e[1]), 1e-5)
            self.assertLess(abs(e[2]), 1e-5)

    def test_timestamps_increase_and_shift_by_one_period_per_pass(self):
        ref = square_loop()
        scans, rows = self.run_passes(ref, ref)
        stamps = np.array([t for _, _, _, t in rows])
        self.assertTrue(np.all(np.diff(stamps) > 0))
        n = len(scans)
        period = (n - 1) * 0.5 + 0.5  # the log's span plus its median interval
        for k in range(3):
            np.testing.assert_allclose(stamps[k * n:(k + 1) * n], 100.0 + 0.5 * np.arange(n) + k * period)
        # The timestamp fields of the lines carry it too (scan and logger timestamp).
        tok = rows[n][0]
        self.assertAlmostEqual(float(tok[2 + 5 + 6]), 100.0 + period, places=5)
        self.assertAlmostEqual(float(tok[2 + 5 + 8]), 100.0 + period, places=5)

    def test_every_pass_has_the_same_ranges(self):
        ref = square_loop()
        scans, rows = self.run_passes(ref, ref)
        for i, (tok, _, _, _) in enumerate(rows):
            self.assertEqual(tok[:7], scans[i % len(scans)][:7])

    def test_drifting_odometry_repeats_its_increments_and_drifts_over_the_join(self):
        # Every step of the log has the same odometry error: the join gets it too.
        err = np.array([0.02, -0.01, math.radians(-1.5)])
        ref = square_loop()
        odom = chained(ref, err)
        _, rows = self.run_passes(ref, odom)
        n = len(ref)
        poses = np.array([p for _, _, p, _ in rows])
        for k in range(3):
            np.testing.assert_allclose(score.between(poses[k * n:(k + 1) * n - 1], poses[k * n + 1:(k + 1) * n]),
                                       score.between(odom[:-1], odom[1:]), atol=1e-5)
        want = score.compose(score.between(ref[-1], ref[0]), err)
        for k in (1, 2):
            np.testing.assert_allclose(score.between(poses[k * n - 1], poses[k * n]), want, atol=1e-5)
        # Pass 1 is the log's own odometry; the later ones start elsewhere (drift).
        np.testing.assert_allclose(poses[:n], odom, atol=1e-5)
        self.assertGreater(np.hypot(*(poses[n, :2] - odom[0, :2])), 0.05)

    def test_the_join_takes_the_error_of_the_most_alike_step(self):
        # Straight 0.3 m steps, one step j exactly like the drive back from the last pose to
        # the first (M), and a long last step; step j has its own odometry error.
        M = np.array([1.0, 0.2, 0.5])
        straight = np.array([0.3, 0.0, 0.0])
        ref = [np.zeros(3)]
        for step in [straight] * 3 + [M] + [straight] * 3:
            ref.append(score.compose(ref[-1], step))
        ref.append(score.compose(np.zeros(3), score.between(M, np.zeros(3))))  # last: M before the first
        ref = np.array(ref)
        np.testing.assert_allclose(score.between(ref[-1], ref[0]), M, atol=1e-12)
        errors = [np.array([0.01, 0.0, 0.0])] * (len(ref) - 1)
        errors[3] = np.array([0.05, 0.03, 0.02])
        odom = [ref[0]]
        for a, b, e in zip(ref[:-1], ref[1:], errors):
            odom.append(score.compose(odom[-1], score.compose(score.between(a, b), e)))
        np.testing.assert_allclose(repeat_log.join_odometry(ref, np.array(odom)),
                                   score.compose(M, errors[3]), atol=1e-12)

    def test_files_written_and_a_laser_off_the_origin_refused(self):
        ref = square_loop()
        scans = flaser_lines(ref, ref)
        with tempfile.TemporaryDirectory() as d:
            log, tum = os.path.join(d, 'in.log.gz'), os.path.join(d, 'ref.tum')
            with gzip.open(log, 'wt') as f:
                f.write('# test\nPARAM robot_frontlaser_offset 0.0 nohost 0\n')
                for tok in scans:
                    f.write('ODOM 0 0 0 0 0 0 %s host 0\n' % tok[-3])
                    f.write(' '.join(tok) + '\n')
            repeat_log.write_tum(tum, [(100.0 + 0.5 * i, p) for i, p in enumerate(ref)])
            out = os.path.join(d, 'out', 'x')
            subprocess.run([sys.executable, SCRIPT, log, tum, out, '--passes', '4'], check=True,
                           stdout=subprocess.DEVNULL)
            with gzip.open(out + '.log.gz', 'rt') as f:
                lines = f.read().splitlines()
            self.assertEqual(sum(1 for x in lines if x.startswith('FLASER')), 4 * len(ref))
            self.assertEqual(sum(1 for x in lines if x.startswith('PARAM')), 1)
            self.assertFalse(any(x.startswith('ODOM') for x in lines))
            gt, od = score.load(out + '.gt.tum'), score.load(out + '.odom.tum')
            self.assertEqual(len(gt), 4 * len(ref))
            np.testing.assert_allclose(gt[:, 0], od[:, 0])
            np.testing.assert_allclose(gt[3 * len(ref):, 1:3], ref[:, :2], atol=1e-6)

            bad = os.path.join(d, 'bad.log')
            with open(bad, 'w') as f:
                f.write('PARAM robot_frontlaser_offset -0.04 nohost 0\n' + ' '.join(scans[0]) + '\n')
            p = subprocess.run([sys.executable, SCRIPT, bad, tum, out], capture_output=True, text=True)
            self.assertNotEqual(p.returncode, 0)
            self.assertIn('off the robot origin', p.stderr)


if __name__ == '__main__':
    unittest.main()
