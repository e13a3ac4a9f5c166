#!/usr/bin/python3
"""How far two sets of registered poses lie from a reference, and whether they
deviate the same way:

  compare_deviations.py REF A.tum B.tum [--markdown LABEL]

For each scan in all three (A and B by equal stamps, REF the nearest within 0.02 s), the deviation of A and of B
from REF (position in the map frame, heading). Prints the rms of each and the
correlation of A's deviations with B's, per axis. Two independent
registration methods that deviate alike from a reference (correlation near 1)
are seeing the reference's error, not their own noise, which would not
correlate (near 0). If their own errors are independent of each other and of
the reference's, the covariance of A's and B's deviations is the variance of
the reference's error: its square root is printed as the common part."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import score  # noqa: E402


def deviations(est, ref, stamps):
    """(dx, dy, dtheta deg) of est from ref at `stamps` (the nearest entry of each)."""
    out = []
    for t in stamps:
        i = int(np.argmin(np.abs(est[:, 0] - t)))
        j = int(np.argmin(np.abs(ref[:, 0] - t)))
        out.append([est[i, 1] - ref[j, 1], est[i, 2] - ref[j, 2],
                    np.degrees(score.wrap(est[i, 3] - ref[j, 3]))])
    return np.array(out)


def correlation(u, v):
    """Pearson correlation; 0 where either side does not vary (nothing co-varies)."""
    su, sv = u.std(), v.std()
    if su == 0 or sv == 0:
        return 0.0
    return float(np.mean((u - u.mean()) * (v - v.mean())) / (su * sv))


def compare(ref, a, b):
    """dict: n, rms position / heading of a and b, correlations x / y / theta."""
    # A and B come from the same log: the same scan has the same stamp (the
    # intel log has scans 0.01 s apart, so nearest-in-time would pair
    # different scans where one side failed).
    stamps = [t for t in a[:, 0]
              if np.min(np.abs(b[:, 0] - t)) < 1e-4 and np.min(np.abs(ref[:, 0] - t)) < 0.02]
    if len(stamps) < 3:
        raise ValueError('fewer than 3 scans in all three trajectories')
    da, db = deviations(a, ref, stamps), deviations(b, ref, stamps)

    def rms(d):
        return float(np.sqrt((d[:, 0] ** 2 + d[:, 1] ** 2).mean())), float(np.sqrt((d[:, 2] ** 2).mean()))

    cov = [float(np.mean((da[:, k] - da[:, k].mean()) * (db[:, k] - db[:, k].mean()))) for k in range(3)]
    return dict(n=len(stamps), a=rms(da), b=rms(db),
                corr=[correlation(da[:, k], db[:, k]) for k in range(3)],
                common=(float(np.sqrt(max(cov[0] + cov[1], 0.0))), float(np.sqrt(max(cov[2], 0.0)))))


def main():
    args = sys.argv[1:]
    label = None
    if len(args) == 5 and args[3] == '--markdown':
        label = args[4]
        args = args[:3]
    if len(args) != 3:
        sys.exit(__doc__)
    ref, a, b = (score.load(p) for p in args)
    r = compare(ref, a, b)
    if label is not None:  # a row of bench/run_registration_check.sh's table
        print('| %s | %d | %.4f m, %.3f deg | %.4f m, %.3f deg | %.2f, %.2f, %.2f | %.4f m, %.3f deg |'
              % (label, r['n'], *r['a'], *r['b'], *r['corr'], *r['common']))
        return
    print('%d scans; A from the reference %.4f m, %.3f deg rms; B %.4f m, %.3f deg rms; '
          'correlation of their deviations x %.2f, y %.2f, theta %.2f; common part %.4f m, %.3f deg'
          % (r['n'], r['a'][0], r['a'][1], r['b'][0], r['b'][1], *r['corr'], *r['common']))


if __name__ == '__main__':
    main()
