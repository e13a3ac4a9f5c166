#!/usr/bin/python3
"""Checks the loop edges of a run (loops.csv of fuzzy_slam_offline) against a reference
trajectory: for each candidate, the edge (query anchor in the target anchor's frame)
against the reference's relative pose of the two anchor scans.

With --submaps (the runner's submaps.csv) and --trajectory (its trajectory.tum) each
edge is also judged by the submaps' content: the reference pose of each submap's frame
is the median, over its scans, of where the reference puts that scan composed with the
scan's offset from the anchor in the run. An anchor scan registered badly inside its own
submap (a sharp turn) then no longer makes a right match look wrong, nor hides a wrong
one: the content is what the match moved.

  check_loops.py LOOPS.csv REF [--ref-compose x,y,theta] [--base-offset x,y,theta]
                 [--wrong 0.3] [--submaps SUBMAPS.csv --trajectory TRAJ.tum]

Anchors are base poses; the reference is (after --ref-compose) a laser trajectory, so the
laser's pose on the base (--base-offset, default 0) is taken off. An accepted edge more
than --wrong metres (or 5 degrees) off is a wrong loop; exit 1 if there is any."""
import argparse
import csv
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import score  # noqa: E402


def content_frames(submaps_path, base_traj, base_ref):
    """{anchor stamp: reference pose of the submap's frame by its content} (see above).
    base_traj: the run's base poses (t, x, y, theta)."""
    frames = {}
    with open(submaps_path) as f:
        for row in csv.DictReader(f):
            t0, t1 = float(row['first_stamp']), float(row['last_stamp'])
            m = (base_traj[:, 0] >= t0 - 1e-6) & (base_traj[:, 0] <= t1 + 1e-6)
            scans = base_traj[m]
            if len(scans) == 0:
                continue
            anchor = scans[0, 1:4]
            est = []
            for s in scans:
                i = int(np.argmin(np.abs(base_ref[:, 0] - s[0])))
                if abs(base_ref[i, 0] - s[0]) > 0.05:
                    continue
                est.append(score.compose(base_ref[i, 1:4], score.between(s[1:4], anchor)))
            if not est:
                continue
            est = np.array(est)
            th = est[0, 2] + np.median(score.wrap(est[:, 2] - est[0, 2]))
            frames[round(scans[0, 0], 3)] = np.array([np.median(est[:, 0]), np.median(est[:, 1]), th])
    return frames


def check(loops_path, base_ref, wrong_m=0.3, wrong_deg=5.0, verbose=True, frames=None):
    """(accepted, wrong, median error m, max error m) of the loop edges in loops_path,
    against base_ref (array of t, x, y, theta: base poses); with `frames`
    (content_frames()) against the submaps' content frames instead of the anchors."""
    def base_at(t):
        if frames is not None:
            k = round(t, 3)
            if k in frames:
                return frames[k]
            raise ValueError('no submap starts at t=%.3f' % t)
        i = int(np.argmin(np.abs(base_ref[:, 0] - t)))
        if abs(base_ref[i, 0] - t) > 0.05:
            raise ValueError('no reference pose at t=%.3f' % t)
        return base_ref[i, 1:4]

    accepted, wrong, errs = 0, 0, []
    with open(loops_path) as f:
        for row in csv.DictReader(f):
            if row['accepted'] != '1':
                continue
            truth = score.between(base_at(float(row['target_anchor_stamp'])),
                                  base_at(float(row['query_anchor_stamp'])))
            edge = np.array([float(row['edge_x']), float(row['edge_y']), float(row['edge_theta'])])
            e = score.between(truth, edge)
            d, dth = math.hypot(e[0], e[1]), abs(math.degrees(e[2]))
            accepted += 1
            errs.append(d)
            if d > wrong_m or dth > wrong_deg:
                wrong += 1
                if verbose:
                    print('WRONG loop %s -> %s: %.3f m, %.2f deg (%s)'
                          % (row['target_submap'], row['query_submap'], d, dth, row['reason']))
    errs = np.array(errs) if errs else np.zeros(1)
    return accepted, wrong, float(np.median(errs)), float(errs.max())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('loops')
    ap.add_argument('reference')
    ap.add_argument('--ref-compose', default=None)
    ap.add_argument('--base-offset', default='0,0,0')
    ap.add_argument('--wrong', type=float, default=0.3)
    ap.add_argument('--submaps', default=None)
    ap.add_argument('--trajectory', default=None)
    a = ap.parse_args()
    ref = score.load(a.reference)
    if a.ref_compose:
        ref = np.column_stack([ref[:, 0], score.compose(ref[:, 1:4], np.array([float(v) for v in a.ref_compose.split(',')]))])
    off = np.array([float(v) for v in a.base_offset.split(',')])
    base = np.column_stack([ref[:, 0], score.compose(ref[:, 1:4], score.between(off, np.zeros(3)))])
    frames = None
    if a.submaps and a.trajectory:
        traj = score.load(a.trajectory)
        frames = content_frames(a.submaps, np.column_stack(
            [traj[:, 0], score.compose(traj[:, 1:4], score.between(off, np.zeros(3)))]), base)
    accepted, wrong, med, mx = check(a.loops, base, a.wrong, frames=frames)
    print('%s: %d accepted loop edges, %d wrong (> %.2f m or 5 deg); edge error median %.3f m, max %.3f m'
          % (a.loops, accepted, wrong, a.wrong, med, mx))
    sys.exit(1 if wrong else 0)


if __name__ == '__main__':
    main()
