#!/usr/bin/python3
"""Faulty copies of a CARMEN log (issue 18), for tests and bench/run_quality.py.

  faulty_logs.py gap SRC DST FIRST COUNT   FLASER scans FIRST..FIRST+COUNT-1 with every
                                           range 0 (unreadable): a gap the robot drives through
  faulty_logs.py rotate SRC DST DEG        every beam turned DEG counter-clockwise (as
                                           ROBOTLASER1 lines, odometry unchanged)

SRC may be gzipped. `rotate` expects FLASER scans over the 180 deg in front, the laser at the
robot origin (intel).
"""
import gzip
import math
import sys


def _open(path):
    return gzip.open(path, 'rt') if path.endswith('.gz') else open(path)


def gap_log(src, dst, first, count):
    k = 0
    with _open(src) as f, open(dst, 'w') as o:
        for line in f:
            if line.startswith('FLASER'):
                if first <= k < first + count:
                    t = line.split()
                    n = int(t[1])
                    t[2:2 + n] = ['0'] * n
                    line = ' '.join(t) + '\n'
                k += 1
            o.write(line)


def rotated_log(src, dst, turn_deg):
    with _open(src) as f, open(dst, 'w') as o:
        for line in f:
            if not line.startswith('FLASER'):
                if line.startswith('#') or line.startswith('ODOM'):
                    o.write(line)
                continue
            t = line.split()
            n = int(t[1])
            ranges = t[2:2 + n]
            ox, oy, oth, stamp = t[5 + n], t[6 + n], t[7 + n], t[8 + n]
            # ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode n
            #   ranges m(=0) laser_x laser_y laser_theta robot_x robot_y robot_theta
            #   tv rv forward_safety side_safety turn_axis timestamp host logger_timestamp
            head = ['ROBOTLASER1', '0', '%.9f' % (-math.pi / 2 + math.radians(turn_deg)),
                    '%.9f' % math.pi, '%.9f' % (math.pi / n), '81.9', '0.01', '0', str(n)]
            tail = ['0', ox, oy, oth, ox, oy, oth, '0', '0', '0', '0', '0', stamp, 'host', stamp]
            o.write(' '.join(head + ranges + tail) + '\n')


def main(argv):
    if len(argv) == 6 and argv[1] == 'gap':
        gap_log(argv[2], argv[3], int(argv[4]), int(argv[5]))
    elif len(argv) == 5 and argv[1] == 'rotate':
        rotated_log(argv[2], argv[3], float(argv[4]))
    else:
        sys.exit(__doc__)


if __name__ == '__main__':
    main(sys.argv)
