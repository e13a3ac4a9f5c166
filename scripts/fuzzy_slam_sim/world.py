"""The simulated worlds. The building: a closed rectangular passage (a corridor loop) with
boxes, cabinets, pillars and door recesses along its walls, like the corridor with obstacles
and the closed passage of the paper's experiments (its Figures 11-13). The campus: an outdoor
site of buildings, fences, trees and open squares for a long-range laser (campus_world). The
corridor building: a long, feature-poor corridor round a large building (corridor_building_world).

Geometry is a set of wall segments plus circular pillars; `cast` intersects many rays at
once (numpy) and returns the range and the incidence cosine of each hit.
"""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class World:
    segments: np.ndarray  # (N, 4): x0 y0 x1 y1, metres
    circles: np.ndarray  # (K, 3): cx cy r
    route_waypoints: list = field(default_factory=list)  # corridor centre line (closed)
    name: str = "world"
    route_start: tuple = (0.0, 0.0)  # where the drive starts, on the first leg

    def cast(self, origin, angles, max_range):
        """Ranges (inf = no hit within max_range) and |cos incidence| for rays from
        `origin` (x, y) along world-frame `angles` (radians)."""
        o = np.asarray(origin, dtype=float)
        d = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (M, 2)
        best = np.full(len(angles), np.inf)
        cos_inc = np.ones(len(angles))

        if len(self.segments):
            a, b = self.segments[:, :2], self.segments[:, 2:]
            e = b - a  # (N, 2)
            ao = a - o  # (N, 2)
            denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (M, N)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (ao[None, :, 0] * e[None, :, 1] - ao[None, :, 1] * e[None, :, 0]) / denom
                u = (ao[None, :, 0] * d[:, None, 1] - ao[None, :, 1] * d[:, None, 0]) / denom
            hit = (np.abs(denom) > 1e-12) & (t > 1e-6) & (u >= 0.0) & (u <= 1.0)
            t = np.where(hit, t, np.inf)
            idx = np.argmin(t, axis=1)
            tmin = t[np.arange(len(angles)), idx]
            seg_len = np.linalg.norm(e, axis=1)
            normal_cos = np.abs(denom[np.arange(len(angles)), idx]) / np.maximum(seg_len[idx], 1e-12)
            better = tmin < best
            best = np.where(better, tmin, best)
            cos_inc = np.where(better, normal_cos, cos_inc)

        for cx, cy, r in self.circles:
            oc = np.array([cx, cy]) - o
            proj = d @ oc
            disc = proj ** 2 - (oc @ oc - r * r)
            with np.errstate(invalid="ignore"):
                tc = proj - np.sqrt(disc)
            ok = (disc >= 0) & (tc > 1e-6)
            tc = np.where(ok, tc, np.inf)
            better = tc < best
            if better.any():
                tb = np.where(better, tc, 0.0)
                hx = o[0] + tb * d[:, 0] - cx
                hy = o[1] + tb * d[:, 1] - cy
                ccos = np.abs(hx * d[:, 0] + hy * d[:, 1]) / r
                best = np.where(better, tc, best)
                cos_inc = np.where(better, ccos, cos_inc)

        best = np.where(best <= max_range, best, np.inf)
        return best, cos_inc


def _polygon_segments(points):
    pts = list(points)
    return [(pts[i][0], pts[i][1], pts[(i + 1) % len(pts)][0], pts[(i + 1) % len(pts)][1])
            for i in range(len(pts))]


def _box(x0, y0, x1, y1):
    return _polygon_segments([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


# The box standing in the bay of corridor_bay_world (x0, y0, x1, y1): its front face is
# 2.5 m from the south corridor's centre line, so the robot passes it at 2.5-3 m.
BAY_BOX = (5.2, -2.9, 5.8, -2.5)


def corridor_loop_world(bay=False):
    """A 14 m x 9 m building with a 2 m wide corridor running round a 10 m x 5 m core.

    The robot starts at the origin facing +x in the south corridor (corridor centre
    line y = 0) and drives counter-clockwise. Every few metres something breaks the
    straight walls (recess, box, cabinet, pillar) so that a 4 m range finder always sees
    structure along the corridor, as in the paper's corridor with obstacles.

    bay=True: the south wall between x = 4.2 and 7 recedes to y = -3.5 (a bay 2.5 m deep,
    the box that stood there gone) with BAY_BOX standing in it."""
    # Outer wall, counter-clockwise, with door recesses (0.4-0.5 m deep) cut into it.
    bay_wall = [(4.2, -1), (4.2, -3.5), (7.0, -3.5), (7.0, -1)] if bay else []
    outer = [
        (-3, -1), (2.6, -1), (2.6, -1.5), (3.6, -1.5), (3.6, -1)] + bay_wall + [
        (7.4, -1), (7.4, -1.4), (8.2, -1.4), (8.2, -1), (11, -1),  # south wall
        (11, 2.2), (11.5, 2.2), (11.5, 3.2), (11, 3.2), (11, 8),  # east wall
        (6.3, 8), (6.3, 8.45), (5.3, 8.45), (5.3, 8), (1.2, 8), (1.2, 8.4), (0.4, 8.4),
        (0.4, 8), (-3, 8),  # north wall
        (-3, 4.6), (-3.45, 4.6), (-3.45, 3.6), (-3, 3.6),  # west wall
    ]
    # Inner core (the block the corridor runs round), with recesses facing the corridor.
    inner = [
        (-1, 1), (4.5, 1), (4.5, 1.4), (5.3, 1.4), (5.3, 1), (9, 1),
        (9, 4.0), (8.6, 4.0), (8.6, 4.8), (9, 4.8), (9, 6),
        (3.0, 6), (3.0, 5.6), (2.2, 5.6), (2.2, 6), (-1, 6),
        (-1, 2.8), (-0.6, 2.8), (-0.6, 2.2), (-1, 2.2),
    ]
    segments = _polygon_segments(outer) + _polygon_segments(inner)
    # Boxes and cabinets standing against the walls (<= 0.45 m into the corridor).
    boxes = [
        (0.8, -1, 1.4, -0.6),  # south corridor, outer side
        (5.0, -1, 5.9, -0.65),
        (9.3, -1, 9.9, -0.6),
        (1.8, 0.6, 2.6, 1),  # south corridor, core side
        (6.6, 0.65, 7.0, 1),
        (10.6, 0.3, 11, 1.1),  # east corridor
        (9, 2.4, 9.4, 3.0),
        (10.55, 5.0, 11, 5.6),
        (7.8, 7.6, 8.6, 8),  # north corridor
        (4.0, 6, 4.6, 6.4),
        (-0.4, 7.55, 0.1, 8),
        (-3, 1.2, -2.6, 1.9),  # west corridor
        (-1.4, 4.2, -1, 4.9),
    ]
    if bay:
        boxes = [b for b in boxes if b != (5.0, -1, 5.9, -0.65)] + [BAY_BOX]
    for box in boxes:
        segments += _box(*box)
    circles = np.array([
        (4.0, -0.75, 0.15),  # pillars near the walls
        (8.6, 0.8, 0.12),
        (10.75, 4.2, 0.15),
        (6.9, 7.75, 0.15),
        (-2.7, 6.6, 0.15),
        (-1.25, 0.75, 0.12),
    ])
    waypoints = [(-2, 0), (10, 0), (10, 7), (-2, 7)]  # corridor centre line, CCW
    return World(np.array(segments, dtype=float), circles, waypoints,
                 "corridor_bay" if bay else "corridor_loop")


def _regular_polygon(cx, cy, radius, sides, rotation=0.0):
    a = rotation + 2.0 * np.pi * np.arange(sides) / sides
    return list(zip(cx + radius * np.cos(a), cy + radius * np.sin(a)))


def _rotated_box(cx, cy, length, width, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    corners = [(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2),
               (-length / 2, width / 2)]
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners]


# The campus's road grid: centre lines x = CAMPUS_ROADS_X, y = CAMPUS_ROADS_Y (metres), each
# road's half width; the route drives on the centre lines.
CAMPUS_ROADS_X = ((0.0, 5.0), (130.0, 8.0), (260.0, 6.0), (390.0, 4.0))
CAMPUS_ROADS_Y = ((0.0, 7.0), (120.0, 10.0), (240.0, 6.0))
# The open square: the block between the roads x = 130..260, y = 0..120 holds only a
# pavilion, trees and lamp posts.
CAMPUS_SQUARE = (130.0, 0.0, 260.0, 120.0)
CAMPUS_PAVILION = (190.0, 55.0, 200.0, 65.0)


def campus_buildings():
    """The buildings as polygons (10-60 m sides): two to four per block, none on the square."""
    return [
        # Block x 0..130, y 0..120.
        [(12, 14), (62, 14), (62, 34), (34, 34), (34, 62), (12, 62)],  # L
        [(78, 16), (116, 16), (116, 48), (78, 48)],
        _regular_polygon(88, 84, 17, 6),  # hexagon
        [(14, 80), (40, 80), (40, 104), (14, 104)],
        # Block x 260..390, y 0..120.
        [(272, 14), (332, 14), (332, 56), (318, 56), (318, 30), (286, 30), (286, 56), (272, 56)],  # U
        _rotated_box(352, 84, 40, 18, np.radians(25)),
        _regular_polygon(296, 88, 15, 5, np.radians(90)),  # pentagon
        # Block x 0..130, y 120..240.
        [(12, 134), (68, 134), (68, 164), (12, 164)],
        _rotated_box(96, 200, 25, 25, np.radians(30)),
        [(14, 186), (46, 186), (46, 226), (14, 226)],
        # Block x 130..260, y 120..240.
        [(146, 140), (206, 140), (206, 158), (184, 158), (184, 200), (168, 200), (168, 158),
         (146, 158)],  # T
        _regular_polygon(230, 205, 16, 8, np.radians(22.5)),  # octagon
        # Block x 260..390, y 120..240 (the route drives round it).
        [(274, 136), (334, 136), (334, 156), (274, 156)],
        [(346, 136), (380, 136), (380, 196), (364, 196), (364, 152), (346, 152)],  # L
        [(276, 178), (318, 178), (318, 226), (276, 226)],
    ]


def campus_world():
    """An outdoor campus some 420 m x 270 m for a SICK LMS (80 m): fifteen buildings in six
    blocks between a grid of roads 8-20 m wide, an open square, fences and walls along parts
    of the edge (beyond it nothing: beams find no return), rows of trees along the main avenue
    (y = 120), lamp posts along the road x = 130 and trees scattered over the square.

    The route (CCW corners, 1500 m a lap) is a figure of eight on the road centre lines: east
    along y = 0, north on x = 260, round the block x 260..390, y 120..240, west along the
    avenue (crossing its own path at (260, 120) 500 m after it first passed there), north on
    x = 130, west along y = 240 and south on x = 0 back to the start at (20, 0)."""
    segments = []
    for polygon in campus_buildings():
        segments += _polygon_segments(polygon)
    segments += _box(*CAMPUS_PAVILION)
    # Fences, walls and hedges (open line strings) along parts of the edge, with gates; a
    # garden wall on the square. The south-east and the far east stay open.
    for x0, y0, x1, y1 in [(-20, -16, 200, -16), (215, -16, 330, -16), (-12, 20, -12, 104),
                           (-12, 136, -12, 230), (-12, 256, 90, 256), (100, 256, 200, 256),
                           (210, 256, 300, 256), (405, 150, 405, 250), (150, 100, 205, 100)]:
        segments.append((x0, y0, x1, y1))
    trees = []
    # The avenue's two rows of trees, 12 m either side of its centre line, every 15 m,
    # none on a crossing.
    for x in np.arange(15.0, 385.0, 15.0):
        if min(abs(x - rx) for rx, _ in CAMPUS_ROADS_X) > 12.0:
            trees += [(x, 108.0, 0.3), (x, 132.0, 0.3)]
    # Lamp posts along the road x = 130, 10 m east of its centre line.
    for y in np.arange(20.0, 240.0, 25.0):
        if abs(y - 120.0) > 14.0:
            trees.append((140.0, y, 0.1))
    # Trees scattered over the square (fixed: the world does not depend on the seed).
    rng = np.random.default_rng(20)
    x0, y0, x1, y1 = CAMPUS_SQUARE
    while len(trees) < 90:
        x, y = rng.uniform(x0 + 15, x1 - 15), rng.uniform(y0 + 15, y1 - 25)
        px0, py0, px1, py1 = CAMPUS_PAVILION
        if px0 - 5 < x < px1 + 5 and py0 - 5 < y < py1 + 5:
            continue
        trees.append((x, y, rng.uniform(0.2, 0.5)))
    waypoints = [(0, 0), (260, 0), (260, 240), (390, 240), (390, 120), (130, 120), (130, 240),
                 (0, 240)]
    return World(np.array(segments, dtype=float), np.array(trees, dtype=float), waypoints,
                 "campus", route_start=(20.0, 0.0))


def _notched_wall(start, end, outward, notches):
    """The polyline of a straight wall from `start` to `end` with rectangular notches cut
    into it (away from the corridor, along `outward`): `notches` holds (distance from start,
    width, depth) in order."""
    a, b, m = np.asarray(start, float), np.asarray(end, float), np.asarray(outward, float)
    d = (b - a) / np.linalg.norm(b - a)
    points = [tuple(a)]
    for t, width, depth in notches:
        p, q = a + d * t, a + d * (t + width)
        points += [tuple(p), tuple(p + m * depth), tuple(q + m * depth), tuple(q)]
    return points


def _wall_notches(rng, length, margin, recess_spacing, stub_spacing):
    """Door recesses (about every `recess_spacing` m, 0.9-1.2 m wide, 0.2-0.4 m deep) and
    side corridors (dead ends 2 m wide, 6-12 m deep, about every `stub_spacing` m) along a
    wall of `length` m, none within `margin` of its ends; 0 spacing: none of that kind."""
    notches, t = [], margin
    gaps = [(recess_spacing, 'recess')] if recess_spacing > 0 else []
    gaps += [(stub_spacing, 'stub')] if stub_spacing > 0 else []
    next_at = {kind: margin + rng.uniform(0.2, 1.0) * gap for gap, kind in gaps}
    while next_at:
        kind = min(next_at, key=next_at.get)
        t = next_at[kind]
        gap = recess_spacing if kind == 'recess' else stub_spacing
        width, depth = (rng.uniform(0.9, 1.2), rng.uniform(0.2, 0.4)) if kind == 'recess' else \
            (2.0, rng.uniform(6.0, 12.0))
        if t + width > length - margin:
            break
        if not notches or t > notches[-1][0] + notches[-1][1] + 0.5:
            notches.append((t, width, depth))
        next_at[kind] = t + width + rng.uniform(0.5, 1.5) * gap
    return notches


def corridor_building_world(width=2.4, size=(240.0, 160.0), recess_spacing=15.0, stub_spacing=60.0,
                            pillar_spacing=0.0, seed=20):
    """A long corridor of `width` m running round a building: its centre line a rectangle of
    `size` (x, y) m from the origin, the robot starting at (10, 0) facing +x and driving
    counter-clockwise. The walls are straight but for door recesses, dead-end side corridors
    and (pillar_spacing > 0) pillars standing at the walls: feature-poor corridors like
    infinite-corridor's. The layout depends on `seed` only (not on the run's seed), each wall's
    on its own draws: another width moves no recess."""
    sx, sy = size
    corners = [np.array(c, float) for c in ((0.0, 0.0), (sx, 0.0), (sx, sy), (0.0, sy))]
    h = 0.5 * width
    outer, inner, circles = [], [], []
    for k in range(4):
        p0, p1 = corners[k], corners[(k + 1) % 4]
        d = (p1 - p0) / np.linalg.norm(p1 - p0)
        left = np.array([-d[1], d[0]])  # towards the building's core
        length = float(np.linalg.norm(p1 - p0))
        # The outer wall runs from corner to corner beyond the centre line's ends, the inner
        # one short of them; each (but its first point) is one leg of its polygon.
        o0, o1 = p0 - left * h - d * h, p1 - left * h + d * h
        i0, i1 = p0 + left * h + d * h, p1 + left * h - d * h
        # Notches placed along the centre line (the walls start h before and after p0).
        for i, (wall, a, b, outward, shift) in enumerate(((outer, o0, o1, -left, h), (inner, i0, i1, left, -h))):
            notches = _wall_notches(np.random.default_rng((seed, k, i)), length, 4.0, recess_spacing, stub_spacing)
            wall += _notched_wall(a, b, outward, [(t + shift, w, dep) for t, w, dep in notches])[:-1]
        if pillar_spacing > 0:
            rng = np.random.default_rng((seed, k, 2))
            for t in np.arange(rng.uniform(3.0, 3.0 + pillar_spacing), length - 3.0, pillar_spacing):
                side = left if rng.random() < 0.5 else -left
                c = p0 + d * t + side * (h - 0.2)
                circles.append((c[0], c[1], 0.15))
    segments = _polygon_segments(outer) + _polygon_segments(inner)
    return World(np.array(segments, dtype=float), np.array(circles, dtype=float).reshape(-1, 3),
                 [tuple(c) for c in corners], "corridor_building", route_start=(10.0, 0.0))


WORLDS = {"corridor_loop": corridor_loop_world, "corridor_bay": lambda: corridor_loop_world(bay=True),
          "campus": campus_world, "corridor_building": corridor_building_world}
