"""The simulated robot run: exact motion along the scripted route, wheel odometry, and
laser sweeps (URG-04LX, or SICK LMS: SimParams.laser) of the world from the true laser pose,
paced against wall time (no /clock).

`SimulationRun.run` drives everything; callers hook in through `on_tick` (every physics
step: publish odometry/tf/truth) and `on_sweep` (every scan: hand it to the emulator).
A physics step always happens before the sweep taken at the same instant, so the odometry
a consumer holds when a scan arrives already covers the scan's time."""

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from .laser_model import SickSpec, UrgNoiseParams, render_sick_sweep, render_sweep
from .odometry import OdometryNoiseParams, WheelOdometry
from .route import Route, RouteDriver, RouteParams
from .urg_device import Sweep, UrgSpec
from .world import WORLDS


@dataclass
class SimParams:
    world: str = "corridor_loop"
    world_options: dict = field(default_factory=dict)  # keyword arguments of the world's maker
    seed: int = 1
    physics_hz: float = 50.0
    scan_hz: float = 10.0  # in simulated time: 10 Hz like the real sensor
    speedup: float = 1.0  # >1 runs the simulated time faster than the wall clock
    laser_mount: tuple = (0.145, 0.0, 0.0)  # laser pose in base_link (x, y, yaw)
    route: RouteParams = field(default_factory=RouteParams)
    laser_noise: UrgNoiseParams = field(default_factory=UrgNoiseParams)
    laser: str = "urg04lx"  # or "sick_lms" (render gives metres, `sick` its geometry and noise)
    sick: SickSpec = field(default_factory=SickSpec)
    odometry_noise: OdometryNoiseParams = field(default_factory=OdometryNoiseParams)


def compose(a, b):
    """a (+) b for planar poses (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    yaw = (a[2] + b[2] + math.pi) % (2 * math.pi) - math.pi
    return a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], yaw


@dataclass
class TickState:
    sim_time: float
    true_pose: tuple  # base_link in the world frame
    odom_pose: tuple  # base_link in the odom frame
    true_velocity: tuple  # (v, w) in simulated time
    odom_velocity: tuple


class Simulation:
    """Deterministic given the seed: same params, same truth, odometry and scans."""

    def __init__(self, params: SimParams = SimParams()):
        if params.laser not in ("urg04lx", "sick_lms"):
            raise ValueError("unknown laser %r (known: urg04lx, sick_lms)" % params.laser)
        if params.world not in WORLDS:
            raise ValueError("unknown world %r (known: %s)" % (params.world, ", ".join(WORLDS)))
        self.params = params
        self.spec = UrgSpec()
        self.world = WORLDS[params.world](**params.world_options)
        self.route = Route(self.world.route_waypoints, self.world.route_start, params.route)
        self.driver = RouteDriver(self.route)
        self.true_pose = self.route.pose_at(0.0)
        self.odometry = WheelOdometry(self.true_pose, params.odometry_noise, seed=params.seed)
        self._laser_rng = np.random.default_rng(params.seed + 1000)
        self.dt = 1.0 / params.physics_hz
        self.ticks_per_scan = max(1, int(round(params.physics_hz / params.scan_hz)))
        self.tick_count = 0
        self._lock = threading.Lock()  # tick() and teleport() come from different threads

    @property
    def finished(self):
        return self.driver.finished

    def tick(self) -> TickState:
        with self._lock:
            prev = self.true_pose
            self.true_pose = self.driver.step(self.dt)
            self.odometry.update(prev, self.true_pose, self.dt)
            self.tick_count += 1
            return TickState(self.tick_count * self.dt, self.true_pose, self.odometry.pose,
                             (self.driver.v, _wrap(self.true_pose[2] - prev[2]) / self.dt),
                             (self.odometry.v, self.odometry.w))

    def teleport(self, x, y):
        """The kidnapped robot: set down at the route point nearest (x, y) (world frame) in
        the lap it is driving, heading along the route, and driving on from there. The wheels
        do not turn during the jump, so the odometry does not see it. Returns the new pose."""
        with self._lock:
            self.driver.s = self.route.nearest(x, y, self.driver.s)
            self.true_pose = self.route.pose_at(self.driver.s)
            return self.true_pose

    @property
    def sweep_due(self):
        return self.tick_count % self.ticks_per_scan == 0

    def laser_pose(self, base_pose):
        return compose(base_pose, self.params.laser_mount)

    def render(self, base_pose):
        """What the laser measures from the robot at base_pose: the URG's 682 ranges (mm), or
        the SICK's beams (metres, no-return = its no_return value)."""
        if self.params.laser == "sick_lms":
            return render_sick_sweep(self.world, self.laser_pose(base_pose), self._laser_rng,
                                     self.params.sick)
        return render_sweep(self.world, self.laser_pose(base_pose), self._laser_rng,
                            self.params.laser_noise, self.spec)


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class SimulationRun:
    """Runs a Simulation against the wall clock (physics_hz * speedup ticks per second)."""

    def __init__(self, sim: Simulation, on_tick=None, on_sweep=None, hold_after_finish=None):
        self.sim = sim
        self.on_tick = on_tick or (lambda stamp, state: None)
        self.on_sweep = on_sweep or (lambda stamp, state, sweep: None)
        self.hold_after_finish = hold_after_finish  # None: keep scanning until stopped
        self.stop_event = threading.Event()
        self.finished_event = threading.Event()

    def run(self):
        period = self.sim.dt / self.sim.params.speedup
        next_wake = time.time()
        finished_at = None
        while not self.stop_event.is_set():
            state = self.sim.tick()
            now = time.time()
            self.on_tick(now, state)
            if self.sim.sweep_due:
                sweep = Sweep.from_measurable(now, self.sim.render(state.true_pose), self.sim.spec)
                self.on_sweep(now, state, sweep)
            if self.sim.finished and finished_at is None:
                finished_at = now
                self.finished_event.set()
            if finished_at is not None and self.hold_after_finish is not None and \
                    now - finished_at >= self.hold_after_finish:
                break
            next_wake += period
            delay = next_wake - time.time()
            if delay > 0:
                self.stop_event.wait(delay)
            elif delay < -0.5:
                next_wake = time.time()  # fell far behind (busy machine): do not burst
