"""What the simulated-log writers (sim_long_loop.py, sim_campus.py) share: driving a Simulation
to its end, one sweep at a time, with the truth and the odometry of each sweep written as TUM
trajectories of the laser (OUT_PREFIX.gt.tum, OUT_PREFIX.odom.tum)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'scripts'))
from fuzzy_slam_sim.simulation import compose  # noqa: E402
from fuzzy_slam_sim.tum import TumWriter  # noqa: E402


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
