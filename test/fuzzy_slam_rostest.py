"""Shared pieces of the fuzzy_slam rostest checkers (imported, not a node).

SimScanSource drives the simulated robot of scripts/fuzzy_slam_sim round its corridor
loop and publishes what a robot with a URG-04LX would: LaserScans on /scan (frame
`laser`), odometry on /tf (odom -> base_link) and the laser mount on /tf_static. Stamps
are wall time (rostests here run without /clock). Checkers can stop the scan stream
while tf goes on, and inject scans of their own.
"""

import math
import os
import subprocess
import sys
import threading
import time

import numpy as np
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TransformStamped, Twist
from sensor_msgs.msg import LaserScan

_HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, os.path.join(_HERE, "..", "scripts"))

from fuzzy_slam_sim.laser_model import beam_angles  # noqa: E402
from fuzzy_slam_sim.simulation import SimParams, Simulation  # noqa: E402

PACKAGE_DIR = os.path.normpath(os.path.join(_HERE, ".."))


def datasets_dir():
    """../shared/datasets next to the checkout, or $FUZZY_SLAM_DATASETS."""
    return os.environ.get("FUZZY_SLAM_DATASETS") or os.path.normpath(
        os.path.join(PACKAGE_DIR, "..", "shared", "datasets"))


def find_executable(name):
    """A program of this package in the devel space (catkin puts it in devel/lib/fuzzy_slam)."""
    import roslib.packages
    paths = roslib.packages.find_node("fuzzy_slam", name)
    if not paths:
        raise RuntimeError("cannot find the fuzzy_slam executable %s (built?)" % name)
    return paths[0]


def log_to_bag(log, bag, *args):
    """Converts a recorded log into a rosbag with log_to_rosbag; the finished
    process (stdout and stderr together) for the caller to check."""
    return subprocess.run([find_executable("log_to_rosbag"), log, bag] + list(args),
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, timeout=120)


# -d 2: wait after advertising, or the first messages (the /tf_static laser
# mount, sent once) can go out before the nodelet's subscription is up.
PLAY = ["rosbag", "play", "--clock", "-q", "-d", "2"]


def play_bag(bag, rate):
    """Plays `bag` with /clock at `rate` to the end; the finished process."""
    return subprocess.run(PLAY + ["-r", str(rate), bag], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, universal_newlines=True, timeout=3600)


def _transform(stamp, parent, child, pose):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y = pose[0], pose[1]
    t.transform.rotation.z = math.sin(pose[2] / 2)
    t.transform.rotation.w = math.cos(pose[2] / 2)
    return t


def known_cells(grid):
    return sum(1 for v in grid.data if v != -1)


def wait_for(predicate, timeout, what, period=0.05):
    """Poll `predicate` until it returns something truthy; fail with `what` after `timeout`
    wall seconds. A generous bound on waiting, not a timing assertion."""
    deadline = time.time() + timeout
    while time.time() < deadline and not rospy.is_shutdown():
        value = predicate()
        if value:
            return value
        time.sleep(period)
    raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))


class SimScanSource:
    def __init__(self, speedup=1.0, seed=1, laser_frame="laser", publish_odom=True,
                 publish_cmd_vel=False, scan_every=1, world="corridor_loop", start_after=0.0):
        params = SimParams(world=world, seed=seed, speedup=speedup)
        params.route.laps = 3.0  # keep driving for the whole test
        self.sim = Simulation(params)
        if start_after > 0.0:
            # The robot placed `start_after` s of driving along the route, its odometry
            # starting there at zero: a robot switched on somewhere in a known building.
            for _ in range(int(round(start_after / self.sim.dt))):
                self.sim.tick()
            self.sim.odometry.pose = (0.0, 0.0, 0.0)
        self.speedup = speedup
        self.laser_frame = laser_frame
        self.angles = beam_angles(self.sim.spec)
        self.increment = 2.0 * math.pi / self.sim.spec.ares
        self.publish_odom = publish_odom
        self.scan_every = scan_every  # publish every n-th sweep only (motion between scans)
        self._sweeps = 0
        self.scan_pub = rospy.Publisher("/scan", LaserScan, queue_size=20)
        # The robot's command, taken as the true velocity (a perfect controller).
        self.cmd_pub = rospy.Publisher("/cmd_vel", Twist, queue_size=20) if publish_cmd_vel else None
        self.truth = {}  # scan stamp (ns) -> true base pose (x, y, yaw)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.static_tf.sendTransform(_transform(rospy.Time.now(), "base_link", laser_frame,
                                                self.sim.params.laser_mount))
        self.scans_enabled = True
        # True: the robot stands still (odometry keeps coming, with new stamps), e.g. while a
        # checker injects scans, so that a long pause does not leave the mapped area behind.
        self.robot_stopped = False
        self.scans_published = 0
        self.last_scan = None  # the last LaserScan sent by the stream
        self.last_tick = None  # (stamp, true base pose) of the last odometry sent
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def make_scan(self, stamp, base_pose):
        ranges_mm = self.sim.render(base_pose)
        m = LaserScan()
        m.header.stamp = stamp
        m.header.frame_id = self.laser_frame
        m.angle_min = float(self.angles[0])
        m.angle_increment = self.increment
        m.angle_max = float(self.angles[-1])
        m.range_min = 0.02
        m.range_max = 5.6
        m.scan_time = 0.1
        m.ranges = (ranges_mm / 1000.0).astype(np.float32).tolist()  # 0 = no echo: invalid
        return m

    def _run(self):
        period = self.sim.dt / self.speedup
        next_wake = time.time()
        state = None
        while not self._stop.is_set() and not rospy.is_shutdown():
            if state is None or not self.robot_stopped:
                state = self.sim.tick()
            stamp = rospy.Time.now()
            if self.publish_odom:
                self.tf.sendTransform(_transform(stamp, "odom", "base_link", state.odom_pose))
            self.last_tick = (stamp, state.true_pose)
            if self.cmd_pub is not None:
                cmd = Twist()
                cmd.linear.x, cmd.angular.z = state.true_velocity
                self.cmd_pub.publish(cmd)
            due = self.sim.sweep_due
            if due:
                self._sweeps += 1
            if due and self.scans_enabled and self._sweeps % self.scan_every == 0:
                scan = self.make_scan(stamp, state.true_pose)
                self.scan_pub.publish(scan)
                self.last_scan = scan
                self.truth[stamp.to_nsec()] = state.true_pose
                self.scans_published += 1
            next_wake += period
            time.sleep(max(0.0, next_wake - time.time()))

    def teleport(self, x, y):
        """The kidnapped robot (Simulation.teleport): carried to the route point nearest
        (x, y), its odometry not seeing the jump. Returns the new true base pose."""
        return self.sim.teleport(x, y)

    def fresh_scan(self):
        """A scan seen from where the robot is now, stamped like the odometry just sent (for
        checkers that inject scans while the stream is stopped)."""
        stamp, pose = self.last_tick
        return self.make_scan(stamp, pose)

    def wait_scans(self, count, timeout=60.0):
        """Wait until `count` more scans were published by the stream."""
        target = self.scans_published + count
        wait_for(lambda: self.scans_published >= target, timeout, "%d scans" % count)

    def stop(self):
        self._stop.set()
        self._thread.join(2.0)


class Diagnostics:
    """Latest values of the nodelet's diagnostic tasks, by task name ("scan input", ...)."""

    def __init__(self, node_name="fuzzy_slam"):
        self.node_name = node_name
        self.lock = threading.Lock()
        self.status = {}
        self.history = {}  # task -> every (level, message) received, in order
        self.updates = 0  # diagnostics messages of this node received
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._cb, queue_size=10)

    def _cb(self, msg):
        with self.lock:
            if any(s.name.startswith(self.node_name + ": ") for s in msg.status):
                self.updates += 1
            for s in msg.status:
                prefix = self.node_name + ": "
                if s.name.startswith(prefix):
                    task = s.name[len(prefix):]
                    self.status[task] = (s.level, s.message,
                                         {kv.key: kv.value for kv in s.values})
                    self.history.setdefault(task, []).append((s.level, s.message))

    def wait_fresh(self, updates=2, timeout=30.0):
        """Wait for `updates` new diagnostics messages (the updater runs at 1 Hz), so that the
        values read next describe the present, not a second ago."""
        with self.lock:
            target = self.updates + updates
        wait_for(lambda: self.updates >= target, timeout, "%d fresh diagnostics" % updates)

    def clear(self):
        """Forget what was received (a node of the same name started again)."""
        with self.lock:
            self.status.clear()
            self.history.clear()

    def seen(self, task):
        """How many statuses of `task` were received so far (an index into history)."""
        with self.lock:
            return len(self.history.get(task, []))

    def since(self, task, index):
        """The (level, message) statuses of `task` received after the first `index`."""
        with self.lock:
            return list(self.history.get(task, [])[index:])

    def value(self, task, key):
        with self.lock:
            entry = self.status.get(task)
        return None if entry is None else entry[2].get(key)

    def number(self, task, key):
        v = self.value(task, key)
        return None if v is None else float(v)

    def wait_number(self, task, key, predicate, timeout=30.0):
        def ok():
            v = self.number(task, key)
            return v is not None and predicate(v)
        wait_for(ok, timeout, "diagnostics '%s' / '%s'" % (task, key))
        return self.number(task, key)


def yaw_of(q):
    """Yaw of a planar quaternion (geometry_msgs/Quaternion)."""
    return 2.0 * math.atan2(q.z, q.w)


def relative(p0, p1):
    """p0^-1 (+) p1 for planar poses (x, y, yaw): p1 seen from p0."""
    c, s = math.cos(p0[2]), math.sin(p0[2])
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    return (c * dx + s * dy, -s * dx + c * dy, math.atan2(math.sin(p1[2] - p0[2]), math.cos(p1[2] - p0[2])))


def wait_for_poses_to_settle(lock, poses, last_stamp, timeout, quiet=10.0):
    """After a bag ended, wait until the pose stream (a list of stamped messages filled by a
    subscriber under `lock`) has reached `last_stamp` and no new pose came for `quiet` s: the
    nodelet works through its queue for a while on a busy machine, and a scan near the end may
    be skipped (missing tf), so the very last stamp is not required."""
    seen = {"n": -1, "since": time.time()}

    def settled():
        with lock:
            n = len(poses)
            last = poses[-1].header.stamp.to_sec() if poses else 0.0
        if n != seen["n"]:
            seen["n"], seen["since"] = n, time.time()
        return last >= last_stamp - 1e-3 and time.time() - seen["since"] > quiet

    wait_for(settled, timeout, "the poses of the bag's last scans")

