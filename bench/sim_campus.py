#!/usr/bin/python3
"""Writes a log of the simulated outdoor campus (scripts/fuzzy_slam_sim's campus world, no ROS,
no wall clock) for the scale benchmark: a figure-of-eight drive of some 1.6 km on the campus
roads (a 500 m loop, then back to the start and on past it), seen by a SICK LMS (80 m, no-return
81.91 m) at 5 Hz, with wheel odometry whose errors are scaled by `--odometry-error`.

  sim_campus.py OUT_PREFIX [--seed 1] [--odometry-error 1] [--beams 361] [--scan-hz 5]

Writes OUT_PREFIX.log.gz (CARMEN: the PARAM lines of a SICK CARMEN log, then an ODOM and a FLASER
line per scan, both holding the odometry), OUT_PREFIX.gt.tum (true laser poses) and
OUT_PREFIX.odom.tum (laser poses by odometry)."""
import argparse
import gzip
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'scripts'))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sim_log  # noqa: E402
from fuzzy_slam_sim.laser_model import SickSpec  # noqa: E402
from fuzzy_slam_sim.odometry import OdometryNoiseParams, scaled_noise  # noqa: E402
from fuzzy_slam_sim.route import RouteParams  # noqa: E402
from fuzzy_slam_sim.simulation import SimParams, Simulation  # noqa: E402

# The campus robot: a wheelchair-sized outdoor base, the SICK 0.2 m ahead of its axle.
LASER_MOUNT = (0.2, 0.0, 0.0)
ROUTE = RouteParams(corner_radius=4.0, laps=1.08, cruise_speed=2.5, turn_speed=1.2, accel=0.5,
                    start_pause=2.0, end_pause=2.0)
# Its wheels: wider track than the corridor robot's, smaller wheel-radius mismatch (outdoor
# tyres), the same share of turn lost to the track width, slip on paving.
ODOMETRY = OdometryNoiseParams(half_track=0.25, left_scale=1.0001, right_scale=0.9999,
                               track_scale=1.02, slip_sigma=0.002)


def campus_params(seed, odometry_error=1.0, beams=361, scan_hz=5.0):
    return SimParams(world='campus', seed=seed, scan_hz=scan_hz, laser_mount=LASER_MOUNT, route=ROUTE,
                     odometry_noise=scaled_noise(ODOMETRY, odometry_error), laser='sick_lms',
                     sick=SickSpec(beams=beams))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('out_prefix')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--odometry-error', type=float, default=1.0)
    ap.add_argument('--beams', type=int, default=361, choices=(181, 361))
    ap.add_argument('--scan-hz', type=float, default=5.0)
    a = ap.parse_args()
    sim = Simulation(campus_params(a.seed, a.odometry_error, a.beams, a.scan_hz))
    with gzip.open(a.out_prefix + '.log.gz', 'wt') as f:
        f.write('# simulated campus (scripts/fuzzy_slam_sim campus world), SICK LMS %d beams, %g Hz, '
                'odometry error x%g, seed %d\n' % (a.beams, a.scan_hz, a.odometry_error, a.seed))
        f.write(sim_log.param_lines(sim.params.sick, LASER_MOUNT, ROUTE, 80.99))
        n = sim_log.write_carmen_sick(sim, a.out_prefix, f)
    print('%s: %d scans, route %.1f m' % (a.out_prefix, n, sim.route.length))


if __name__ == '__main__':
    main()
