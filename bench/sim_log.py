"""What the simulated-log writers (sim_long_loop.py, sim_campus.py, sim_corridors.py) share: driving a Simulation
to its end, one sweep at a time, with the truth and the odometry of each sweep written as TUM
trajectories of the laser (OUT_PREFIX.gt.tum, OUT_PREFIX.odom.tum), and the CARMEN lines of a
SICK log."""
import contextlib
import gzip
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'scripts'))
from fuzzy_slam_sim.simulation import compose  # noqa: E402
from fuzzy_slam_sim.tum import TumWriter  # noqa: E402


def param_lines(spec, laser_mount, route, laser_max):
    """The PARAM lines a CARMEN log of a SICK (spec: SickSpec) on a robot carries (laser and
    robot modules): the laser `laser_mount` ahead of the base, `laser_max` its stated range."""
    params = [('laser_front_laser_dev', '/dev/ttyUSB0'), ('laser_front_laser_type', 'LMS'),
              ('laser_front_laser_baud', '500000'),
              ('laser_front_laser_resolution', '%g' % (spec.fov_deg / (spec.beams - 1))),
              ('laser_front_laser_fov', '%g' % spec.fov_deg), ('laser_front_laser_flipped', '0'),
              ('laser_front_laser_use_remission', 'none'), ('laser_rear_laser_dev', 'none'),
              ('robot_frontlaser_offset', '%g' % laser_mount[0]), ('robot_rearlaser_offset', '0.0'),
              ('robot_front_laser_max', '%g' % laser_max), ('robot_use_laser', 'on'), ('robot_use_sonar', 'off'),
              ('robot_max_t_vel', '%g' % route.cruise_speed), ('robot_acceleration', '%g' % route.accel),
              ('logger_laser', 'on'), ('logger_odometry', 'on')]
    return ''.join('PARAM %s %s nohost 0\n' % p for p in params)


def write_carmen_sick(sim, out_prefix, f, range_format='%.3f'):
    """Writes the ODOM and FLASER lines of every sweep of `sim` (a SICK, ranges in metres) to
    `f`, both holding the odometry (ranges written with `range_format`), and the TUM files (see
    sweeps); returns the sweep count."""
    n = 0
    for t, state, ranges, laser_odom in sweeps(sim, out_prefix):
        odom = state.odom_pose
        f.write('ODOM %.6f %.6f %.6f %.6f %.6f 0 %.6f sim %.6f\n'
                % (odom[0], odom[1], odom[2], state.odom_velocity[0], state.odom_velocity[1], t, t))
        f.write('FLASER %d %s %.6f %.6f %.6f %.6f %.6f %.6f %.6f sim %.6f\n'
                % (len(ranges), ' '.join(range_format % r for r in ranges), laser_odom[0], laser_odom[1],
                   laser_odom[2], odom[0], odom[1], odom[2], t, t))
        n += 1
    return n


def sweeps(sim, out_prefix):
    """Yields (t, state, ranges, laser pose by odometry) for every sweep until the drive ends,
    writing the true and the odometry laser poses of each."""
    os.makedirs(os.path.dirname(os.path.abspath(out_prefix)), exist_ok=True)
    gt, odom_tum = TumWriter(out_prefix + '.gt.tum'), TumWriter(out_prefix + '.odom.tum')
    try:
        while not sim.finished:
            state = sim.tick()
            if not sim.sweep_due:
                continue
            laser_odom = sim.laser_pose(state.odom_pose)
            yield state.sim_time, state, sim.render(state.true_pose), laser_odom
            gt.write(state.sim_time, compose(state.true_pose, sim.params.laser_mount))
            odom_tum.write(state.sim_time, laser_odom)
    finally:
        gt.close()
        odom_tum.close()


@contextlib.contextmanager
def written_log(script, args):
    """Runs the log writer bench/SCRIPT PREFIX ARGS into a temporary directory and reads its log
    back (for the tests): yields PREFIX, the PARAM lines (name: value), the FLASER lines (their
    fields) and the number of ODOM lines."""
    with tempfile.TemporaryDirectory() as d:
        prefix = os.path.join(d, 'log')
        subprocess.run([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), script), prefix] +
                       list(args), check=True, stdout=subprocess.DEVNULL)
        with gzip.open(prefix + '.log.gz', 'rt') as f:
            lines = f.read().splitlines()
        params = {ln.split()[1]: ln.split()[2] for ln in lines if ln.startswith('PARAM')}
        yield (prefix, params, [ln.split() for ln in lines if ln.startswith('FLASER')],
               sum(ln.startswith('ODOM') for ln in lines))
