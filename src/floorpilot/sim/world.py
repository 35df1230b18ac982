"""Site and route generation: a floor, up to a few coloured routes and clutter, from a seed.

A route is a random walk of waypoints (its patterns' reference circles): legs of random length
inside what the camera sees (`camera_info(config).legs`), turns up to
``simulator.max_turn_deg``, every circle inside the floor with a margin and clear of every
other circle. Home sits on the first waypoint, the Destination on the last, a path pattern on
each one between with its axis along the route tangent (`place_route`). Routes may cross;
other routes' patterns are distractors. Harsh floors get clutter that never covers a circle.
The same generator state gives the same site, and a site equals itself saved and loaded.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorpilot.config import Config, PatternsConfig
from floorpilot.geometry.coverage import LegRange, camera_info
from floorpilot.patterns.layout import PatternKind, PatternLayout, PatternPose, layout_pattern
from floorpilot.patterns.placement import place_route
from floorpilot.sim.site import HARSH_FLOORS, Clutter, ClutterKind, FloorKind, Route, Site

__all__ = [
    "DISTRACTOR_RGB",
    "SiteGenerationError",
    "cable_centreline_m",
    "circles_of",
    "clutter_distance_m",
    "generate_clutter",
    "generate_route",
    "generate_site",
    "generate_site_seeded",
    "route_colours",
    "wrong_disc_diameters_m",
]

FloatArray = NDArray[np.float64]

#: Colours of clutter that belongs to no route (clutter also takes the route inks).
DISTRACTOR_RGB: dict[str, tuple[int, int, int]] = {
    "yellow": (230, 200, 40),
    "orange": (235, 125, 30),
    "purple": (120, 50, 150),
    "brown": (125, 85, 50),
    "grey": (128, 128, 128),
    "black": (22, 22, 24),
    "white": (245, 245, 242),
}
_RGB_ROUTES = ("red", "green", "blue")
_DISC_RANGE_M = (0.03, 0.40)
_DISC_TOLERANCE = 0.15  # a disc within ±15 % of a pattern diameter would not be "wrong"


class SiteGenerationError(ValueError):
    """A site could not be generated from the configuration; the message is one line."""


def _file_exact(angle_rad: float) -> float:
    """The nearest angle that survives the site file's degrees exactly (rad → deg → rad)."""
    for _ in range(8):
        back = math.radians(math.degrees(angle_rad))
        if back == angle_rad:
            break
        angle_rad = back
    return angle_rad


def _file_exact_layout(p: PatternLayout, geometry: PatternsConfig) -> PatternLayout:
    pose = replace(p.pose, heading_rad=_file_exact(p.pose.heading_rad))
    return layout_pattern(p.kind, pose, geometry, p.colour)


def circles_of(layouts: Sequence[PatternLayout]) -> tuple[FloatArray, FloatArray]:
    """Centres (N, 2) and radii (N,) of every circle of `layouts`, m."""
    circles = [c for layout in layouts for c in layout.circles]
    xy = np.array([c.centre_m for c in circles], dtype=np.float64).reshape(-1, 2)
    return xy, np.array([c.radius_m for c in circles], dtype=np.float64)


def _clear(
    parts: list[tuple[FloatArray, FloatArray]], xy: FloatArray, r: FloatArray, clearance_m: float
) -> bool:
    """True where circles (xy, r) keep `clearance_m` between rims from all circles in `parts`."""
    for pxy, pr in parts:
        gap = np.hypot(xy[:, None, 0] - pxy[None, :, 0], xy[:, None, 1] - pxy[None, :, 1])
        if np.any(gap - r[:, None] - pr[None, :] < clearance_m):
            return False
    return True


def _inside(xy: FloatArray, r: FloatArray, size_m: tuple[float, float], margin_m: float) -> bool:
    lo = xy - r[:, None] >= margin_m
    hi = xy + r[:, None] <= np.asarray(size_m) - margin_m
    return bool(np.all(lo & hi))


# --------------------------------------------------------------------------------------------
# Routes


def route_colours(config: Config, floor: FloorKind) -> tuple[str, ...]:
    """Colours of ``simulator.routes`` routes: black for one route on a clean floor, else
    red, green, blue, then any further configured colours in config order."""
    n, colours = config.simulator.routes, config.patterns.colours
    if n == 1 and floor is FloorKind.CLEAN and "black" in colours:
        return ("black",)
    order = [c for c in _RGB_ROUTES if c in colours] + [c for c in colours if c not in _RGB_ROUTES]
    if n > len(order):
        raise SiteGenerationError(
            f"simulator.routes: {n} routes need {n} colours but patterns.colours has "
            f"{len(order)} ({', '.join(order)}); add colours or lower simulator.routes"
        )
    return tuple(order[:n])


def generate_route(
    config: Config,
    colour: str,
    rng: np.random.Generator,
    placed: Sequence[PatternLayout] = (),
    *,
    legs: LegRange | None = None,
    edge_margin_m: float = 0.5,
    clearance_m: float = 0.05,
    attempts: int = 40,
    max_proposals: int = 60_000,
) -> Route:
    """One route of `colour`: its circles keep `clearance_m` from the rims of `placed` and
    of each other, and `edge_margin_m` from the floor's edges.

    A random walk from a random Home proposes up to `attempts` next waypoints a step (leg
    uniform in `legs`, default ``camera_info(config).legs``; turn uniform in ±max_turn_deg),
    steps back where stuck and starts afresh when stuck too often. After `max_proposals`
    proposals in all it raises `SiteGenerationError`: an impossible configuration fails in
    bounded time (about a second)."""
    sim, g = config.simulator, config.patterns
    legs = camera_info(config).legs if legs is None else legs
    size_m = (float(sim.site_size_m[0]), float(sim.site_size_m[1]))
    if not legs.feasible:
        raise SiteGenerationError(
            f"camera: no leg length lets the camera see the next pattern "
            f"(min {legs.min_m:.2f} m > max {legs.max_m:.2f} m); check camera and patterns"
        )
    where = (
        f"simulator: cannot place route {colour!r} ({sim.n_path_patterns} path patterns, "
        f"legs {legs.min_m:.2f}–{legs.max_m:.2f} m) on a {size_m[0]:g} × {size_m[1]:g} m site"
    )
    reach = g.spacing_m + g.large_diameter_m / 2  # every circle of a pattern lies this close
    room = [s - 2 * (edge_margin_m + reach) for s in size_m]
    if min(room) <= 0 or math.hypot(*room) < legs.min_m:
        raise SiteGenerationError(f"{where}: the site is smaller than one leg")
    n_legs, max_turn_rad = sim.n_path_patterns + 1, math.radians(sim.max_turn_deg)
    budget = max_proposals

    def step(
        points: list[FloatArray], headings: list[float], parts: list[tuple[FloatArray, FloatArray]]
    ) -> tuple[FloatArray, float, FloatArray, FloatArray] | None:
        """The next waypoint, its leg's heading and the circles it fixes: the pattern on the
        current waypoint (and on the last leg the Destination); None when none fits."""
        nonlocal budget
        k = len(points) - 1
        last = k == n_legs - 1
        kind = PatternKind.HOME if k == 0 else PatternKind.PATH
        r_next = np.array([(g.small_diameter_m if last else g.large_diameter_m) / 2])
        earlier = np.array(points[:-1]).reshape(-1, 2)
        for _ in range(min(attempts, budget)):
            budget -= 1
            length = rng.uniform(legs.min_m, legs.max_m)
            h_in = headings[-1] if k else rng.uniform(-math.pi, math.pi)
            h_out = h_in + (rng.uniform(-max_turn_rad, max_turn_rad) if k else 0.0)
            q = points[-1] + length * np.array([math.cos(h_out), math.sin(h_out)])
            if not _inside(q[None, :], r_next, size_m, edge_margin_m):
                continue
            if len(earlier) and np.min(np.hypot(*(earlier - q).T)) < legs.min_m:
                continue  # no loop back near an earlier pattern of this route
            if not _clear(parts, q[None, :], r_next, clearance_m):
                continue
            h = math.atan2(math.sin(h_in) + math.sin(h_out), math.cos(h_in) + math.cos(h_out))
            x, y = (float(v) for v in points[-1])
            new = [layout_pattern(kind, PatternPose(x, y, h), g, colour)]
            if last:
                pose = PatternPose(float(q[0]), float(q[1]), h_out)
                new.append(layout_pattern(PatternKind.DESTINATION, pose, g, colour))
            xy, r = circles_of(new)
            if not _inside(xy, r, size_m, edge_margin_m) or not _clear(parts, xy, r, clearance_m):
                continue
            if last and not _clear([circles_of(new[:1])], *circles_of(new[1:]), clearance_m):
                continue
            return q, h_out, xy, r
        return None

    def walk() -> list[tuple[float, float]] | None:
        nonlocal budget
        budget -= 1
        m = edge_margin_m + reach
        start = np.array([rng.uniform(m, size_m[0] - m), rng.uniform(m, size_m[1] - m)])
        parts = [circles_of(placed)]
        if not _clear(parts, start[None, :], np.array([g.large_diameter_m / 2]), clearance_m):
            return None
        points, headings, backtracks = [start], list[float](), 3 * n_legs
        while len(points) <= n_legs:
            found = step(points, headings, parts)
            if found is not None:
                points.append(found[0])
                headings.append(found[1])
                parts.append((found[2], found[3]))
            elif len(points) > 1 and backtracks > 0 and budget > 0:
                backtracks -= 1
                del points[-1], headings[-1], parts[-1]
            else:
                return None
        return [(float(x), float(y)) for x, y in points]

    while budget > 0:
        points = walk()
        if points is not None:
            layouts = place_route(points, colour, g)
            return Route(colour=colour, patterns=tuple(_file_exact_layout(p, g) for p in layouts))
    raise SiteGenerationError(
        f"{where} within {max_proposals} proposed waypoints; enlarge simulator.site_size_m "
        "or lower simulator.n_path_patterns, simulator.routes or simulator.max_turn_deg"
    )


# --------------------------------------------------------------------------------------------
# Clutter: footprints (for the renderer, the map plot and tests alike) and generation


def cable_centreline_m(clutter: Clutter, n: int = 33) -> FloatArray:
    """Centre line of a cable, (n, 2): an arc of its length whose tangent turns by `curl`
    radians from end to end; (x_m, y_m) is its midpoint, `heading_rad` its tangent there."""
    length, h = clutter.size_m[0], clutter.heading_rad
    s = np.linspace(-length / 2, length / 2, n)
    kappa = clutter.curl / length
    if abs(kappa) < 1e-9:
        dx, dy = s * math.cos(h), s * math.sin(h)
    else:
        dx = (np.sin(h + kappa * s) - math.sin(h)) / kappa
        dy = (math.cos(h) - np.cos(h + kappa * s)) / kappa
    return np.column_stack([clutter.x_m + dx, clutter.y_m + dy])


def clutter_distance_m(clutter: Clutter, points_xy_m: ArrayLike) -> FloatArray:
    """Distance from each point (N, 2) to the footprint of `clutter` (0 inside), m.

    A disc is a circle of its diameter, a cable its centre line thickened to its width; every
    other kind (tape, box, stain, logo) lies within its length × width rectangle along
    `heading_rad`."""
    pts = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    if clutter.kind is ClutterKind.DISC:
        d = np.hypot(pts[:, 0] - clutter.x_m, pts[:, 1] - clutter.y_m) - clutter.size_m[0] / 2
    elif clutter.kind is ClutterKind.CABLE:
        line = cable_centreline_m(clutter)
        a, ab = line[:-1], np.diff(line, axis=0)
        ap = pts[:, None, :] - a[None, :, :]
        t = np.clip(np.sum(ap * ab, axis=2) / np.sum(ab * ab, axis=1), 0.0, 1.0)
        near = ap - t[:, :, None] * ab[None, :, :]
        d = np.min(np.hypot(near[..., 0], near[..., 1]), axis=1) - clutter.size_m[1] / 2
    else:
        c, s = math.cos(clutter.heading_rad), math.sin(clutter.heading_rad)
        rel = pts - (clutter.x_m, clutter.y_m)
        u, v = rel[:, 0] * c + rel[:, 1] * s, rel[:, 1] * c - rel[:, 0] * s
        du = np.maximum(np.abs(u) - clutter.size_m[0] / 2, 0.0)
        d = np.hypot(du, np.maximum(np.abs(v) - clutter.size_m[1] / 2, 0.0))
    return np.maximum(d, 0.0)


def wrong_disc_diameters_m(geometry: PatternsConfig) -> tuple[tuple[float, float], ...]:
    """Intervals of stray-disc diameters: 0.03–0.4 m less ±15 % around the large and the
    small pattern diameters."""
    gaps = sorted(
        (d * (1 - _DISC_TOLERANCE), d * (1 + _DISC_TOLERANCE))
        for d in (geometry.small_diameter_m, geometry.large_diameter_m)
    )
    out, lo = [], _DISC_RANGE_M[0]
    for g_lo, g_hi in gaps:
        out.append((lo, min(g_lo, _DISC_RANGE_M[1])))
        lo = max(lo, g_hi)
    out.append((lo, _DISC_RANGE_M[1]))
    return tuple((a, b) for a, b in out if b > a)


def _clutter_size(
    kind: ClutterKind, rng: np.random.Generator, discs: tuple[tuple[float, float], ...]
) -> tuple[float, float, float]:
    """Length, width and curl of one item of `kind`, m, m, rad."""
    if kind is ClutterKind.TAPE:
        return rng.uniform(0.3, 1.5), rng.uniform(0.03, 0.05), 0.0
    if kind is ClutterKind.DISC:
        widths = np.array([b - a for a, b in discs])
        lo, hi = discs[int(rng.choice(len(discs), p=widths / widths.sum()))]
        d = rng.uniform(lo, hi)
        return d, d, 0.0
    if kind is ClutterKind.BOX:
        return rng.uniform(0.3, 0.6), rng.uniform(0.3, 0.6), 0.0
    if kind is ClutterKind.CABLE:
        return rng.uniform(0.5, 2.0), 0.01, rng.uniform(-math.pi, math.pi)
    length = rng.uniform(0.1, 0.5) if kind is ClutterKind.STAIN else rng.uniform(0.1, 0.3)
    return length, length * rng.uniform(0.5, 1.0), 0.0  # stain, logo


def _clutter_rgb(
    rng: np.random.Generator, route_rgb: list[tuple[int, int, int]]
) -> tuple[int, int, int]:
    """Half the time a route's ink (so colour alone cannot tell a pattern), else another."""
    pool = route_rgb if route_rgb and rng.random() < 0.5 else list(DISTRACTOR_RGB.values())
    base = np.array(pool[int(rng.integers(len(pool)))], dtype=np.float64)
    red, green, blue = (int(v) for v in np.clip(np.rint(base + rng.normal(0, 12, 3)), 0, 255))
    return (red, green, blue)


def generate_clutter(
    config: Config,
    routes: Sequence[Route],
    rng: np.random.Generator,
    *,
    clearance_m: float = 0.05,
    attempts: int = 100,
) -> tuple[Clutter, ...]:
    """Poisson(``clutter_per_m2`` × floor area) distractors, each wholly on the floor and
    at least `clearance_m` from every circle's rim. Kinds take turns in a shuffled order, so
    all appear once there are six items; an item that finds no room is left out."""
    sim = config.simulator
    sx, sy = (float(v) for v in sim.site_size_m)
    count = int(rng.poisson(sim.clutter_per_m2 * sx * sy))
    discs = wrong_disc_diameters_m(config.patterns)
    kinds = [k for k in ClutterKind if discs or k is not ClutterKind.DISC]
    order = [kinds[int(i)] for i in rng.permutation(len(kinds))]
    route_rgb = [config.patterns.colours[r.colour].ink_rgb for r in routes]
    xy, r = circles_of([p for route in routes for p in route.patterns])
    items: list[Clutter] = []
    for i in range(count):
        kind = order[i % len(order)]
        length, width, curl = _clutter_size(kind, rng, discs)
        rgb = _clutter_rgb(rng, route_rgb)
        m = (length if kind is ClutterKind.DISC else length + width) / 2  # all of it on the floor
        for _ in range(attempts if min(sx, sy) > 2 * m else 0):
            x, y = float(rng.uniform(m, sx - m)), float(rng.uniform(m, sy - m))
            h = _file_exact(float(rng.uniform(-math.pi, math.pi)))
            item = Clutter(kind, x, y, h, (float(length), float(width)), rgb, float(curl))
            if not len(r) or np.all(clutter_distance_m(item, xy) - r >= clearance_m):
                items.append(item)
                break
    return tuple(items)


def generate_site(
    config: Config,
    rng: np.random.Generator,
    *,
    edge_margin_m: float = 0.5,
    clearance_m: float = 0.05,
) -> Site:
    """A site from ``config.simulator``: the floor, ``routes`` routes and, on harsh floors,
    clutter. Pure: the same generator state gives the same site.

    Circles keep `edge_margin_m` from the floor's edges and `clearance_m` between rims (of
    any route, and to clutter). Raises `SiteGenerationError` (one line) when the routes do
    not fit or there are more routes than colours."""
    sim = config.simulator
    harsh = sim.floor == "harsh"
    floor = HARSH_FLOORS[int(rng.integers(len(HARSH_FLOORS)))] if harsh else FloorKind(sim.floor)
    texture_seed = int(rng.integers(0, 2**31 - 1))
    legs = camera_info(config).legs
    routes: list[Route] = []
    for colour in route_colours(config, floor):
        prior = [p for route in routes for p in route.patterns]
        route = generate_route(
            config,
            colour,
            rng,
            prior,
            legs=legs,
            edge_margin_m=edge_margin_m,
            clearance_m=clearance_m,
        )
        routes.append(route)
    clutter: tuple[Clutter, ...] = ()
    if floor in HARSH_FLOORS:
        clutter = generate_clutter(config, routes, rng, clearance_m=clearance_m)
    return Site(
        size_m=(float(sim.site_size_m[0]), float(sim.site_size_m[1])),
        floor=floor,
        seed=texture_seed,
        routes=tuple(routes),
        clutter=clutter,
        geometry=config.patterns,
    )


def generate_site_seeded(config: Config) -> Site:
    """`generate_site` with a generator seeded by ``config.simulator.seed``."""
    return generate_site(config, np.random.default_rng(config.simulator.seed))
