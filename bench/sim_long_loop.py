#!/usr/bin/python3
"""Writes a long-loop log of the simulated world (scripts/fuzzy_slam_sim, no ROS, no
wall clock) for the benchmark: the robot drives `--laps` times round the corridor loop
with wheel odometry whose turn error is scaled by `--odometry-error` (1 = the simulator's
own), the URG-04LX sweeps at 10 Hz.

  sim_long_loop.py OUT_PREFIX [--laps 3] [--odometry-error 2] [--seed 1]

Writes OUT_PREFIX.log.gz (CARMEN ROBOTLASER1 lines: ranges, laser and robot pose by
odometry), OUT_PREFIX.gt.tum (true laser poses) and OUT_PREFIX.odom.tum (laser poses by
odometry)."""
import argparse
import gzip
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'scripts'))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sim_log  # noqa: E402
from fuzzy_slam_sim.laser_model import beam_angles  # noqa: E402
from fuzzy_slam_sim.odometry import OdometryNoiseParams, scaled_noise  # noqa: E402
from fuzzy_slam_sim.route import RouteParams  # noqa: E402
from fuzzy_slam_sim.simulation import SimParams, Simulation  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('out_prefix')
    ap.add_argument('--laps', type=float, default=3.0)
    ap.add_argument('--odometry-error', type=float, default=2.0)
    ap.add_argument('--seed', type=int, default=1)
    a = ap.parse_args()
    odo = scaled_noise(OdometryNoiseParams(), a.odometry_error)
    sim = Simulation(SimParams(seed=a.seed, route=RouteParams(laps=a.laps), odometry_noise=odo))
    angles = beam_angles(sim.spec)
    step = angles[1] - angles[0]
    n = 0
    with gzip.open(a.out_prefix + '.log.gz', 'wt') as f:
        f.write('# simulated corridor loop, %g laps, odometry error x%g, seed %d\n'
                % (a.laps, a.odometry_error, a.seed))
        for t, state, ranges_mm, laser_odom in sim_log.sweeps(sim, a.out_prefix):
            ranges = ranges_mm / 1000.0
            f.write('ROBOTLASER1 0 %.9f %.9f %.9f 5.6 0.01 0 %d %s 0 %.6f %.6f %.6f %.6f %.6f %.6f '
                    '0 0 0 0 0 %.6f sim %.6f\n'
                    % (angles[0], angles[-1] - angles[0] + step, step, len(ranges),
                       ' '.join('%.3f' % r for r in ranges), laser_odom[0], laser_odom[1], laser_odom[2],
                       state.odom_pose[0], state.odom_pose[1], state.odom_pose[2], t, t))
            n += 1
    print('%s: %d scans, route %.1f m' % (a.out_prefix, n, sim.route.length))


if __name__ == '__main__':
    main()
