#!/usr/bin/python3
"""Where a trajectory's ATE comes from: how much of it is the shape of the
whole map (a scale or a stretch along one axis, fitted as a similarity and as
an affine map of the positions), how much is slow (the error smoothed over
WINDOW scans) against scan-to-scan, and, over several runs of the same log
(seeds), how much all of them share (the mean of their aligned errors: what
the scans, the method or the reference put there, not the odometry's draw).

  error_structure.py REF EST [EST ...] [--window 61] [--max-dt 0.02]

Every EST is matched to REF by timestamp and aligned rigidly (score.py);
the common part needs every EST to match the same reference poses.
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import score  # noqa: E402


def rms(d):
    return float(np.sqrt(np.mean(np.sum(np.atleast_2d(d.T).T ** 2, axis=1)))) if len(d) else 0.0


def aligned_error(est_all, ref_all, max_dt):
    """Reference indices and the position error (n x 2) of the rigidly aligned estimate."""
    ie, ir = score.match(est_all, ref_all, max_dt)
    est, ref = est_all[ie, 1:3], ref_all[ir, 1:3]
    _, t, R = score.align_se2(est, ref)
    return ir, est @ R.T + t - ref


def shape_fits(est, ref):
    """How the estimate's shape differs from the reference's: the RMS left
    after the best similarity and after the best affine map of est onto ref;
    the estimate's size against the reference's (1 / the similarity's scale:
    below 1 a smaller map); and its principal stretches against the reference
    (est ~ N ref: the singular values of N, larger first) with the direction
    of the larger one (deg, in the reference frame)."""
    a, b = est - est.mean(0), ref - ref.mean(0)
    theta = math.atan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    R = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    ar = a @ R.T
    s = float(np.sum(ar * b) / np.sum(ar * ar))
    M = np.linalg.lstsq(a, b, rcond=None)[0].T  # ref ~ M est
    N = np.linalg.lstsq(b, a, rcond=None)[0].T  # est ~ N ref
    _, stretch, vt = np.linalg.svd(N)
    return dict(similarity=rms(s * ar - b), size=1.0 / s, affine=rms(a @ M.T - b),
                stretch=(float(stretch[0]), float(stretch[1])),
                axis_deg=float(math.degrees(math.atan2(vt[0][1], vt[0][0])) % 180.0))


def smooth(d, window):
    """Each column's moving average over `window` samples (edges padded)."""
    k = np.ones(window) / window
    lo, hi = window // 2, window - 1 - window // 2
    return np.column_stack([np.convolve(np.pad(d[:, j], (lo, hi), mode='edge'), k, mode='valid')
                            for j in range(d.shape[1])])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('reference')
    ap.add_argument('estimates', nargs='+')
    ap.add_argument('--window', type=int, default=61)
    ap.add_argument('--max-dt', type=float, default=0.02)
    a = ap.parse_args()
    ref = score.load(a.reference)
    runs = []
    print('| trajectory | poses | ATE (rigid) | similarity: left, size | affine: left, stretches, axis of the first '
          '| slow part (%d-scan mean) | the rest |' % a.window)
    print('|---|---|---|---|---|---|---|')
    for path in a.estimates:
        est = score.load(path)
        ir, d = aligned_error(est, ref, a.max_dt)
        ie, _ = score.match(est, ref, a.max_dt)
        f = shape_fits(est[ie, 1:3], ref[ir, 1:3])
        slow = smooth(d, a.window)
        print('| %s | %d | %.4f | %.4f, %.5f | %.4f, %.5f / %.5f, %.0f deg | %.4f | %.4f |' % (
            path, len(d), rms(d), f['similarity'], f['size'], f['affine'], f['stretch'][0], f['stretch'][1],
            f['axis_deg'], rms(slow), rms(d - slow)))
        runs.append((ir, d))
    if len(runs) < 2:
        return
    if any(len(ir) != len(runs[0][0]) or np.any(ir != runs[0][0]) for ir, _ in runs):
        sys.exit('the estimates match different reference poses: no common part')
    D = np.array([d for _, d in runs])
    common = D.mean(axis=0)
    print('\nCommon to the %d runs (the mean aligned error): rms %.4f m' % (len(runs), rms(common)))
    for path, d in zip(a.estimates, D):
        c = float(np.sum(d * common) / math.sqrt(np.sum(d * d) * np.sum(common * common)))
        print('- %s: its own part (minus the common) %.4f m, correlation with the common %.2f' % (
            path, rms(d - common), c))


if __name__ == '__main__':
    main()
