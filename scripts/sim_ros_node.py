#!/usr/bin/python3
"""ROS node `fuzzy_slam_sim`: the simulated robot driving its scripted route round the
corridor loop, carrying a virtual URG-04LX that MRPT's driver (the nodelet in driver mode)
reads over TCP and/or a pseudo-terminal. Wall time throughout (no /clock).

Publishes
  tf odom -> base_link        noisy wheel odometry, 50 Hz (simulated time)
  tf base_link -> laser       static laser mount (~publish_laser_tf)
  odom (nav_msgs/Odometry)    the same odometry
  ground_truth (nav_msgs/Odometry)  exact base pose in ~truth_frame
  ~route_finished (std_msgs/Bool, latched)  true once the route is driven
Service ~unplug (std_srvs/SetBool): true pulls the sensor's cable (TCP port closed, pty hung
  up) while the robot drives on; false plugs it in again (same port / link, fresh device).
Service ~teleport (fuzzy_slam/Teleport: x y in ~truth_frame): the kidnapped robot, set down
  at the route point nearest (x, y), heading along the route, driving on; the odometry
  does not see the jump (Simulation.teleport). Answers with the pose set down at.
Writes ~truth_tum (exact laser poses at every sweep) and ~odom_tum (odometry laser poses).

Private parameters: tcp_port (10940; -1 = no TCP), tcp_host, pty_link ("" = no pty),
speedup (1.0), seed (1), laps (1.15), truth_tum, odom_tum, frames (odom_frame, base_frame,
laser_frame, truth_frame), publish_laser_tf (true), wait_for_host (true: the robot starts
when a driver is measuring), exit_after_finish (-1 = keep running; >= 0: exit that many
seconds after the route is done), record (served sweeps as URG .dat), verbose.
"""

import math
import os
import sys
import threading
import types

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import rospy  # noqa: E402
import tf2_ros  # noqa: E402
from geometry_msgs.msg import Pose2D, TransformStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402
from std_srvs.srv import SetBool, SetBoolResponse  # noqa: E402

from fuzzy_slam_sim.cli import SweepRecorder, start_emulator  # noqa: E402
from fuzzy_slam_sim.simulation import SimParams, Simulation, SimulationRun  # noqa: E402
from fuzzy_slam_sim.tum import TumWriter  # noqa: E402

from fuzzy_slam.srv import Teleport, TeleportResponse  # noqa: E402


def _quaternion(yaw):
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def _transform(stamp, parent, child, pose):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y = pose[0], pose[1]
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
     t.transform.rotation.w) = _quaternion(pose[2])
    return t


def _odometry(stamp, frame, child, pose, velocity):
    m = Odometry()
    m.header.stamp = stamp
    m.header.frame_id = frame
    m.child_frame_id = child
    m.pose.pose.position.x, m.pose.pose.position.y = pose[0], pose[1]
    o = m.pose.pose.orientation
    o.x, o.y, o.z, o.w = _quaternion(pose[2])
    m.twist.twist.linear.x, m.twist.twist.angular.z = velocity
    return m


class SimNode:
    def __init__(self):
        p = lambda name, default: rospy.get_param("~" + name, default)  # noqa: E731
        self.frames = types.SimpleNamespace(
            odom=p("odom_frame", "odom"), base=p("base_frame", "base_link"),
            laser=p("laser_frame", "laser"), truth=p("truth_frame", "world"))
        params = SimParams(seed=int(p("seed", 1)), speedup=float(p("speedup", 1.0)))
        params.route.laps = float(p("laps", 1.15))
        if params.speedup <= 0:
            raise ValueError("~speedup must be positive, got %g" % params.speedup)
        self.sim = Simulation(params)
        self.speedup = params.speedup
        self.wait_for_host = bool(p("wait_for_host", True))
        self.exit_after_finish = float(p("exit_after_finish", -1.0))

        tcp_port = int(p("tcp_port", 10940))
        link_args = types.SimpleNamespace(
            tcp=tcp_port if tcp_port >= 0 else None, tcp_host=p("tcp_host", "127.0.0.1"),
            pty=p("pty_link", "") or None, verbose=bool(p("verbose", False)))
        self.emulator, where = start_emulator(link_args, rospy.loginfo)
        self.recorder = SweepRecorder(p("record", "") or None, self.emulator.spec)
        self.truth_tum = TumWriter(p("truth_tum", "")) if p("truth_tum", "") else None
        self.odom_tum = TumWriter(p("odom_tum", "")) if p("odom_tum", "") else None

        self.tf = tf2_ros.TransformBroadcaster()
        self.odom_pub = rospy.Publisher("odom", Odometry, queue_size=50)
        self.truth_pub = rospy.Publisher("ground_truth", Odometry, queue_size=50)
        self.finished_pub = rospy.Publisher("~route_finished", Bool, queue_size=1, latch=True)
        self.finished_pub.publish(Bool(False))
        if p("publish_laser_tf", True):
            self.static_tf = tf2_ros.StaticTransformBroadcaster()
            self.static_tf.sendTransform(_transform(rospy.Time.now(), self.frames.base,
                                                    self.frames.laser, params.laser_mount))
        rospy.Service("~unplug", SetBool, self.on_unplug)
        rospy.Service("~teleport", Teleport, self.on_teleport)
        rospy.loginfo("fuzzy_slam_sim: virtual URG-04LX ready (%s); route %.1f m, speedup %g",
                      where, self.sim.route.length, self.speedup)

    def on_unplug(self, req):
        """~unplug true: the sensor's cable is pulled (links closed, the robot drives on);
        false: plugged in again on the same port / pty link."""
        try:
            (self.emulator.unplug if req.data else self.emulator.plug)()
        except OSError as e:
            return SetBoolResponse(False, "cannot plug the virtual URG in again: %s" % e)
        return SetBoolResponse(True, "unplugged" if req.data else "plugged in")

    def on_teleport(self, req):
        """~teleport x y: the robot carried to the route point nearest (x, y) unseen by
        its wheels."""
        x, y, yaw = self.sim.teleport(req.x, req.y)
        rospy.loginfo("fuzzy_slam_sim: teleported to (%.2f, %.2f, %.0f deg)", x, y,
                      math.degrees(yaw))
        return TeleportResponse(True, "set down at the route point nearest (%.2f, %.2f)"
                                % (req.x, req.y), Pose2D(x, y, yaw))

    def on_tick(self, stamp, state):
        t = rospy.Time.from_sec(stamp)
        scale = lambda v: (v[0] * self.speedup, v[1] * self.speedup)  # noqa: E731
        self.tf.sendTransform(_transform(t, self.frames.odom, self.frames.base, state.odom_pose))
        self.odom_pub.publish(_odometry(t, self.frames.odom, self.frames.base, state.odom_pose,
                                        scale(state.odom_velocity)))
        self.truth_pub.publish(_odometry(t, self.frames.truth, self.frames.base, state.true_pose,
                                         scale(state.true_velocity)))

    def on_sweep(self, stamp, state, sweep):
        if self.truth_tum:
            self.truth_tum.write(stamp, self.sim.laser_pose(state.true_pose))
        if self.odom_tum:
            self.odom_tum.write(stamp, self.sim.laser_pose(state.odom_pose))
        self.recorder.write(sweep)
        self.emulator.publish(sweep)

    def run(self):
        run = SimulationRun(self.sim, self.on_tick, self.on_sweep,
                            hold_after_finish=None if self.exit_after_finish < 0
                            else self.exit_after_finish)
        rospy.on_shutdown(run.stop_event.set)

        def announce():
            run.finished_event.wait()
            if not rospy.is_shutdown():
                rospy.loginfo("fuzzy_slam_sim: route finished (%.1f m)", self.sim.route.length)
                self.finished_pub.publish(Bool(True))

        threading.Thread(target=announce, daemon=True).start()
        if self.wait_for_host:
            rospy.loginfo("fuzzy_slam_sim: waiting for a driver to start measuring")
            while not rospy.is_shutdown() and not any(
                    t.device.measuring for t in self.emulator.transports):
                run.stop_event.wait(0.01)
        try:
            run.run()
        finally:
            self.emulator.stop()


def main():
    rospy.init_node("fuzzy_slam_sim")
    try:
        node = SimNode()
    except (ValueError, OSError) as e:
        rospy.logfatal("fuzzy_slam_sim: %s", e)
        return 1
    node.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
