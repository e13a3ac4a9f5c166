"""The scripted drive: the corridor centre line as straight legs joined by circular
arcs, travelled at a smooth speed profile. `pose_at(s)` gives the exact pose after s
metres, so the truth is analytic rather than integrated."""

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class RouteParams:
    corner_radius: float = 0.7  # m
    laps: float = 1.15  # > 1: drive past the start again to close the loop
    cruise_speed: float = 0.4  # m/s on the straights
    turn_speed: float = 0.3  # m/s on the arcs
    accel: float = 0.3  # m/s^2, speed changes
    start_pause: float = 1.5  # s standing still before driving (driver settles)
    end_pause: float = 1.0  # s standing still at the end


class _Line:
    def __init__(self, p0, p1):
        self.p0, self.p1 = np.asarray(p0, float), np.asarray(p1, float)
        self.length = float(np.linalg.norm(self.p1 - self.p0))
        self.heading = math.atan2(*(self.p1 - self.p0)[::-1])

    def pose(self, s):
        p = self.p0 + (self.p1 - self.p0) * (s / self.length)
        return p[0], p[1], self.heading


class _Arc:
    def __init__(self, center, radius, a0, sweep):
        self.c, self.r, self.a0, self.sweep = np.asarray(center, float), radius, a0, sweep
        self.length = abs(sweep) * radius

    def pose(self, s):
        a = self.a0 + math.copysign(s / self.r, self.sweep)
        x, y = self.c[0] + self.r * math.cos(a), self.c[1] + self.r * math.sin(a)
        return x, y, a + math.copysign(math.pi / 2, self.sweep)


class Route:
    """Closed polygonal route with rounded corners, starting at `start` (a point on the
    first leg) and running through the waypoints in order for `laps` laps."""

    def __init__(self, waypoints, start, params: RouteParams = RouteParams()):
        self.params = params
        pts = [np.asarray(p, float) for p in waypoints]
        n = len(pts)
        r = params.corner_radius
        lap = []
        # Tangent points of each corner; a leg runs from one corner's exit to the next's entry.
        corners = []
        for i in range(n):
            prev, cur, nxt = pts[i - 1], pts[i], pts[(i + 1) % n]
            din = (cur - prev) / np.linalg.norm(cur - prev)
            dout = (nxt - cur) / np.linalg.norm(nxt - cur)
            turn = math.atan2(din[0] * dout[1] - din[1] * dout[0], din @ dout)
            cut = r * math.tan(abs(turn) / 2)
            entry, exit_ = cur - din * cut, cur + dout * cut
            left = np.array([-din[1], din[0]]) * math.copysign(1.0, turn)
            center = entry + left * r
            a0 = math.atan2(*(entry - center)[::-1])
            corners.append((entry, exit_, _Arc(center, r, a0, turn)))
        start = np.asarray(start, float)
        # First leg: from `start` (on leg corners[0].exit -> corners[1].entry) onwards.
        for k in range(n):
            i, j = (k) % n, (k + 1) % n
            leg_from = start if k == 0 else corners[i][1]
            lap.append(_Line(leg_from, corners[j][0]))
            lap.append(corners[j][2])
        lap.append(_Line(corners[0][1], start))
        self._pieces = []
        lap_len = sum(p.length for p in lap)
        total = params.laps * lap_len
        acc = 0.0
        while acc < total - 1e-9:
            for p in lap:
                if p.length < 1e-9:
                    continue
                self._pieces.append((acc, p))
                acc += p.length
                if acc >= total:
                    break
        self.length = total
        self.lap_length = lap_len

    def pose_at(self, s):
        s = min(max(s, 0.0), self.length)
        for s0, piece in reversed(self._pieces):
            if s >= s0:
                return piece.pose(min(s - s0, piece.length))
        return self._pieces[0][1].pose(0.0)

    def nearest(self, x, y, near_s):
        """The arc length of the route point nearest (x, y) within the lap holding near_s
        (1 cm steps)."""
        lap0 = math.floor(min(max(near_s, 0.0), self.length) / self.lap_length) * self.lap_length
        candidates = np.arange(lap0, min(lap0 + self.lap_length, self.length), 0.01)
        d2 = [(px - x) ** 2 + (py - y) ** 2 for px, py, _ in map(self.pose_at, candidates)]
        return float(candidates[int(np.argmin(d2))])

    def on_arc(self, s):
        for s0, piece in reversed(self._pieces):
            if s >= s0:
                return isinstance(piece, _Arc)
        return False


class RouteDriver:
    """Speed control along a Route: pause, accelerate, slow for arcs, stop at the end."""

    def __init__(self, route: Route):
        self.route = route
        self.p = route.params
        self.s = 0.0
        self.v = 0.0
        self.t = 0.0
        self._stopped_at = None

    @property
    def finished(self):
        return self._stopped_at is not None and self.t - self._stopped_at >= self.p.end_pause

    def step(self, dt):
        """Advance dt seconds; returns the exact pose (x, y, yaw)."""
        self.t += dt
        if self.t > self.p.start_pause and self._stopped_at is None:
            remaining = self.route.length - self.s
            look = self.s + 0.5 * self.v ** 2 / self.p.accel + 0.3
            target = self.p.turn_speed if (self.route.on_arc(self.s) or
                                           self.route.on_arc(min(look, self.route.length))) \
                else self.p.cruise_speed
            target = min(target, math.sqrt(2 * self.p.accel * max(remaining, 0.0)))
            dv = max(-self.p.accel * dt, min(self.p.accel * dt, target - self.v))
            self.v = max(self.v + dv, 0.0)
            self.s = min(self.s + self.v * dt, self.route.length)
            if self.route.length - self.s < 1e-4:
                self.v, self._stopped_at = 0.0, self.t
        return self.route.pose_at(self.s)
