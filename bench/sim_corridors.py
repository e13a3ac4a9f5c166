#!/usr/bin/python3
"""Writes a log of a simulated infinite-corridor (scripts/fuzzy_slam_sim's corridor building, no
ROS, no wall clock) with exact truth, for the scale benchmark: some 1.9 km driven round a long
corridor (2.4 m wide, round a 240 m x 160 m building; door recesses about every 5 m, dead-end
side corridors every 30 m, pillars every 10 m), about 1 m and 1 s per scan, seen by a SICK LMS
like infinite-corridor's (180 beams 1 deg apart, ranges in whole centimetres, nothing beyond
50.86 m: no-return 51.1 m), with wheel odometry like the log's synthesized one (2 % long, turns
3 % short, slip).

  sim_corridors.py OUT_PREFIX [--seed 1] [--odometry-error 1] [--scan-hz 1] [--width 2.4]
                   [--recess-spacing 5] [--stub-spacing 30] [--pillar-spacing 10] [--sigma 0.01]
                   [--grazing-dropout 0.5] [--laps 2.4] [--range-step 0] [--floor-ranges]
                   [--range-bias 0] [--layout-seed 20]

Writes OUT_PREFIX.log.gz (CARMEN: PARAM lines, then an ODOM and a FLASER line per scan, both
holding the odometry), OUT_PREFIX.gt.tum (true laser poses) and OUT_PREFIX.odom.tum (laser poses
by odometry)."""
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

# The laser at the robot's origin, as on infinite-corridor.
LASER_MOUNT = (0.0, 0.0, 0.0)
# Its wheels: the synthesized odometry's 2 % long translation and 3 % short turns, a small
# wheel-radius mismatch (heading drift) and slip.
ODOMETRY = OdometryNoiseParams(half_track=0.25, left_scale=1.0199, right_scale=1.0201, track_scale=1.03,
                               slip_sigma=0.003)
# 180 beams 1 deg apart over 179 deg (the PARAM lines say so); readings end at 50.86 m.
SICK = SickSpec(beams=180, fov_deg=179.0, max_range=50.86, no_return=51.1, sigma=0.01, far_dropout_start=35.0)
LASER_MAX = 50.86


def corridor_params(seed, odometry_error=1.0, scan_hz=1.0, width=2.4, recess_spacing=5.0, stub_spacing=30.0,
                    pillar_spacing=10.0, sigma=SICK.sigma, grazing_dropout=SICK.grazing_dropout_probability,
                    laps=2.4, range_step=0.0, floor_ranges=False, range_bias=0.0, layout_seed=20):
    # 1 m/s on the straights, slower round the corners (the 1 s scans a few degrees to some 30 deg apart).
    route = RouteParams(corner_radius=0.8, laps=laps, cruise_speed=scan_hz, turn_speed=0.35 * scan_hz,
                        accel=0.3, start_pause=2.0, end_pause=2.0)
    world = dict(width=width, recess_spacing=recess_spacing, stub_spacing=stub_spacing,
                 pillar_spacing=pillar_spacing, seed=layout_seed)
    sick = SickSpec(**dict(SICK.__dict__, sigma=sigma, grazing_dropout_probability=grazing_dropout,
                           range_step=range_step, floor_ranges=floor_ranges, range_bias=range_bias))
    return SimParams(world='corridor_building', world_options=world, seed=seed, scan_hz=scan_hz,
                     physics_hz=50.0, laser_mount=LASER_MOUNT, route=route,
                     odometry_noise=scaled_noise(ODOMETRY, odometry_error), laser='sick_lms', sick=sick)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('out_prefix')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--odometry-error', type=float, default=1.0)
    ap.add_argument('--scan-hz', type=float, default=1.0, help='scans per second (= per metre: 1 m/s)')
    ap.add_argument('--width', type=float, default=2.4, help='corridor width, m')
    ap.add_argument('--recess-spacing', type=float, default=5.0, help='m between door recesses (0: none)')
    ap.add_argument('--stub-spacing', type=float, default=30.0, help='m between side corridors (0: none)')
    ap.add_argument('--pillar-spacing', type=float, default=10.0, help='m between pillars (0: none)')
    ap.add_argument('--sigma', type=float, default=SICK.sigma, help='range noise, m')
    ap.add_argument('--grazing-dropout', type=float, default=SICK.grazing_dropout_probability,
                    help='share of echoes lost at grazing incidence')
    ap.add_argument('--laps', type=float, default=2.4)
    ap.add_argument('--range-step', type=float, default=0.0,
                    help='m: ranges on this grid (infinite-corridor\'s lie on a 5 cm one); 0: whole cm')
    ap.add_argument('--floor-ranges', action='store_true', help='round ranges down to the grid (else to nearest)')
    ap.add_argument('--range-bias', type=float, default=0.0, help='m added to every range')
    ap.add_argument('--layout-seed', type=int, default=20, help='where the recesses, side corridors and pillars are')
    a = ap.parse_args()
    sim = Simulation(corridor_params(a.seed, a.odometry_error, a.scan_hz, a.width, a.recess_spacing, a.stub_spacing,
                                     a.pillar_spacing, a.sigma, a.grazing_dropout, a.laps, a.range_step,
                                     a.floor_ranges, a.range_bias, a.layout_seed))
    route = sim.params.route
    with gzip.open(a.out_prefix + '.log.gz', 'wt') as f:
        f.write('# simulated infinite-corridor (scripts/fuzzy_slam_sim corridor building), SICK LMS %d beams, '
                '%g Hz, %s, odometry error x%g, seed %d\n'
                % (SICK.beams, a.scan_hz, ' '.join('%s %s' % kv for kv in sim.params.world_options.items()),
                   a.odometry_error, a.seed))
        f.write(sim_log.param_lines(sim.params.sick, LASER_MOUNT, route, LASER_MAX))
        n = sim_log.write_carmen_sick(sim, a.out_prefix, f, range_format='%.2f')
    print('%s: %d scans, route %.1f m' % (a.out_prefix, n, sim.route.length))


if __name__ == '__main__':
    main()
