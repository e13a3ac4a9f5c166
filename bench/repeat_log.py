#!/usr/bin/python3
"""Writes a CARMEN log (FLASER lines, laser at the robot origin) played several times in
a row, as if the robot drove the same building again, for the benchmark's "memory
follows area, not path" case:

  repeat_log.py IN.log[.gz] REF.tum OUT_PREFIX [--passes 5]

Every pass has the same scans. The odometry carries on across the joins: each pass
repeats the log's own odometry increments, starting where the previous pass ended plus
the drive from the last scan's pose back to the first's. That drive's odometry is the
reference motion last -> first with the odometry error of the log's own step whose
reference motion is most alike (nearest in metres plus radians, turn sign kept), so the
join drifts like the rest. Pass k's timestamps are the log's shifted by k times (the
log's span plus its median scan interval): strictly increasing.

Writes OUT_PREFIX.log.gz (the PARAM and comment lines once, then the FLASER lines of
every pass; ODOM lines are dropped, the reader takes the odometry from FLASER),
OUT_PREFIX.gt.tum (REF's pose of every scan, at the new timestamps) and
OUT_PREFIX.odom.tum (the new odometry of every scan).
"""
import argparse
import gzip
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import score  # noqa: E402


def read_log(path):
    """(header lines, FLASER lines as token lists) of a CARMEN log; exits on a laser off
    the robot origin (the odometry fields would then not be laser poses)."""
    opener = gzip.open if path.endswith('.gz') else open
    header, scans = [], []
    with opener(path, 'rt') as f:
        for n, line in enumerate(f, 1):
            tok = line.split()
            if not tok or tok[0] == 'ODOM':
                continue
            if tok[0] == 'FLASER':
                if len(tok) < 2 or len(tok) < int(tok[1]) + 9:
                    sys.exit('%s:%d: FLASER line too short' % (path, n))
                scans.append(tok)
                continue
            if tok[0] == 'PARAM' and len(tok) > 2 and tok[1] in ('robot_frontlaser_offset', 'robot_front_laser_offset'):
                if float(tok[2]) != 0.0:
                    sys.exit('%s:%d: laser %s m off the robot origin; repeat_log.py needs it at the origin'
                             % (path, n, tok[2]))
            header.append(line.rstrip('\n'))
    if not scans:
        sys.exit('%s: no FLASER lines' % path)
    return header, scans


def flaser_fields(tok):
    """(odometry pose, timestamp) of a FLASER token list."""
    k = 2 + int(tok[1])
    return np.array([float(t) for t in tok[k + 3:k + 6]]), float(tok[k + 6])


def reference_poses(ref, stamps, path):
    """The reference pose of every scan, matched by timestamp (within 0.05 s)."""
    out = []
    for t in stamps:
        i = int(np.argmin(np.abs(ref[:, 0] - t)))
        if abs(ref[i, 0] - t) > 0.05:
            sys.exit('%s: no reference pose at t=%.3f' % (path, t))
        out.append(ref[i, 1:4])
    return np.array(out)


def join_odometry(ref_poses, odom):
    """The odometry increment of the drive from the last scan back to the first: the
    reference motion with the odometry error of the most alike step of the log."""
    g = score.between(ref_poses[:-1], ref_poses[1:])
    u = score.between(odom[:-1], odom[1:])
    err = score.between(g, u)
    want = score.between(ref_poses[-1], ref_poses[0])
    dist = np.abs(np.hypot(g[:, 0], g[:, 1]) - math.hypot(want[0], want[1])) + np.abs(score.wrap(g[:, 2] - want[2]))
    return score.compose(want, err[int(np.argmin(dist))])


def repeat(scans, ref_poses, passes):
    """[(FLASER token list, reference pose, odometry pose, timestamp)] of every pass."""
    odom = np.array([flaser_fields(t)[0] for t in scans])
    stamps = np.array([flaser_fields(t)[1] for t in scans])
    if np.any(np.diff(stamps) <= 0):
        sys.exit('repeat_log.py: the log\'s timestamps are not strictly increasing')
    period = stamps[-1] - stamps[0] + (float(np.median(np.diff(stamps))) if len(stamps) > 1 else 1.0)
    steps = score.between(odom[0], odom)  # each scan's odometry from the pass's first
    join = join_odometry(ref_poses, odom) if len(scans) > 1 else np.zeros(3)
    out = []
    start = odom[0]
    for k in range(passes):
        poses = score.compose(np.broadcast_to(start, steps.shape), steps)
        shift = k * period
        for tok, g, p, t in zip(scans, ref_poses, poses, stamps):
            new = list(tok)
            b = 2 + int(tok[1])
            new[b:b + 6] = ['%.6f' % v for v in p] * 2  # both pose fields: the odometry
            new[b + 6] = '%.6f' % (t + shift)
            if len(new) > b + 8:  # logger timestamp
                new[b + 8] = '%.6f' % (float(tok[b + 8]) + shift)
            out.append((new, g, p, t + shift))
        start = score.compose(poses[-1], join)
    return out


def write_tum(path, rows):
    with open(path, 'w') as f:
        for t, p in rows:
            f.write('%.6f %.6f %.6f 0 0 0 %.9f %.9f\n' % (t, p[0], p[1], math.sin(p[2] / 2), math.cos(p[2] / 2)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('input')
    ap.add_argument('reference')
    ap.add_argument('out_prefix')
    ap.add_argument('--passes', type=int, default=5)
    a = ap.parse_args()
    if a.passes < 1:
        ap.error('--passes needs N >= 1')
    header, scans = read_log(a.input)
    ref_poses = reference_poses(score.load(a.reference), [flaser_fields(t)[1] for t in scans], a.reference)
    rows = repeat(scans, ref_poses, a.passes)
    os.makedirs(os.path.dirname(os.path.abspath(a.out_prefix)), exist_ok=True)
    with gzip.open(a.out_prefix + '.log.gz', 'wt') as f:
        f.write('# %s played %d times in a row (bench/repeat_log.py)\n' % (os.path.basename(a.input), a.passes))
        for line in header:
            f.write(line + '\n')
        for tok, _, _, _ in rows:
            f.write(' '.join(tok) + '\n')
    write_tum(a.out_prefix + '.gt.tum', [(t, g) for _, g, _, t in rows])
    write_tum(a.out_prefix + '.odom.tum', [(t, p) for _, _, p, t in rows])
    print('%s: %d passes of %d scans' % (a.out_prefix, a.passes, len(scans)))


if __name__ == '__main__':
    main()
