"""A simulated site: a floor with routes of patterns and clutter, saved as YAML.

World frame: origin at one corner of the floor, x and y along its edges, z up; a robot pose
is (x_m, y_m, heading_rad) with heading CCW from +x. Positions are metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import yaml

from floorpilot.config import PatternsConfig
from floorpilot.patterns.layout import PatternKind, PatternLayout, PatternPose, layout_pattern

__all__ = [
    "HARSH_FLOORS",
    "Clutter",
    "ClutterKind",
    "FloorKind",
    "Pose",
    "Route",
    "Site",
    "SiteError",
    "load_site",
    "save_site",
    "to_robot",
    "to_world",
]

SCHEMA = "floorpilot.site/1"


class SiteError(ValueError):
    """A site file could not be read; the message names the problem in one line."""


class FloorKind(StrEnum):
    CLEAN = "clean"  # plain light tiles with grout lines
    WOOD = "wood"  # wood planks
    CARPET = "carpet"  # speckled carpet
    TILES = "tiles"  # patterned tiles
    CHECKER = "checker"  # checkered tiles


HARSH_FLOORS = (FloorKind.WOOD, FloorKind.CARPET, FloorKind.TILES, FloorKind.CHECKER)


class ClutterKind(StrEnum):
    TAPE = "tape"  # a strip of coloured tape: size = (length, width)
    DISC = "disc"  # a stray disc of a wrong size: size = (diameter, diameter)
    BOX = "box"  # a cardboard box footprint: size = (length, width)
    CABLE = "cable"  # a cable: size = (length, thickness), bent by `curl`
    STAIN = "stain"  # a blotchy stain: size = (length, width)
    LOGO = "logo"  # a printed logo/sticker: size = (length, width)


@dataclass(frozen=True)
class Pose:
    """A robot pose in the world frame."""

    x_m: float
    y_m: float
    heading_rad: float = 0.0


def to_world(pose: Pose, xy_robot_m: tuple[float, float]) -> tuple[float, float]:
    """A floor point in the robot frame at `pose`, in the frame `pose` is given in."""
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    x, y = xy_robot_m
    return (pose.x_m + c * x - s * y, pose.y_m + s * x + c * y)


def to_robot(pose: Pose, xy_world_m: tuple[float, float]) -> tuple[float, float]:
    """A floor point of the frame `pose` is given in, in the robot frame at `pose`."""
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    dx, dy = xy_world_m[0] - pose.x_m, xy_world_m[1] - pose.y_m
    return (c * dx + s * dy, -s * dx + c * dy)


@dataclass(frozen=True)
class Clutter:
    """One distractor on the floor."""

    kind: ClutterKind
    x_m: float
    y_m: float
    heading_rad: float
    size_m: tuple[float, float]
    rgb: tuple[int, int, int]
    curl: float = 0.0  # cables: bend, radians over the length


@dataclass(frozen=True)
class Route:
    """One route: Home, path patterns and Destination in outbound order, one colour."""

    colour: str
    patterns: tuple[PatternLayout, ...]

    @property
    def home(self) -> PatternLayout:
        return self.patterns[0]

    @property
    def destination(self) -> PatternLayout:
        return self.patterns[-1]


@dataclass(frozen=True)
class Site:
    """A floor with its routes and clutter. `seed` drives the floor texture."""

    size_m: tuple[float, float]
    floor: FloorKind
    seed: int
    routes: tuple[Route, ...]
    clutter: tuple[Clutter, ...] = field(default=())
    geometry: PatternsConfig = field(default_factory=PatternsConfig)

    def contains(self, x_m: float, y_m: float, margin_m: float = 0.0) -> bool:
        return (
            margin_m <= x_m <= self.size_m[0] - margin_m
            and margin_m <= y_m <= self.size_m[1] - margin_m
        )

    def route(self, colour: str) -> Route:
        for r in self.routes:
            if r.colour == colour:
                return r
        allowed = ", ".join(r.colour for r in self.routes) or "none"
        raise SiteError(f"route {colour!r} is not in this site; routes: {allowed}")

    # ---- YAML -------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "size_m": list(self.size_m),
            "floor": self.floor.value,
            "seed": self.seed,
            "geometry": self.geometry.model_dump(mode="json"),
            "routes": [
                {
                    "colour": r.colour,
                    "patterns": [
                        {
                            "kind": p.kind.value,
                            "pose": [p.pose.x_m, p.pose.y_m, math.degrees(p.pose.heading_rad)],
                        }
                        for p in r.patterns
                    ],
                }
                for r in self.routes
            ],
            "clutter": [
                {
                    "kind": c.kind.value,
                    "pose": [c.x_m, c.y_m, math.degrees(c.heading_rad)],
                    "size_m": list(c.size_m),
                    "rgb": list(c.rgb),
                    "curl": c.curl,
                }
                for c in self.clutter
            ],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Site:
        try:
            if data.get("schema") != SCHEMA:
                raise SiteError(f"schema: {data.get('schema')!r}; expected {SCHEMA!r}")
            geometry = PatternsConfig.model_validate(data.get("geometry", {}))
            routes = []
            for r in data["routes"]:
                colour = str(r["colour"])
                layouts = []
                for p in r["patterns"]:
                    x, y, heading_deg = (float(v) for v in p["pose"])
                    pose = PatternPose(x, y, math.radians(heading_deg))
                    layouts.append(layout_pattern(PatternKind(p["kind"]), pose, geometry, colour))
                routes.append(Route(colour=colour, patterns=tuple(layouts)))
            clutter = []
            for c in data.get("clutter", []):
                x, y, heading_deg = (float(v) for v in c["pose"])
                length, width = (float(v) for v in c["size_m"])
                red, green, blue = (int(v) for v in c["rgb"])
                clutter.append(
                    Clutter(
                        kind=ClutterKind(c["kind"]),
                        x_m=x,
                        y_m=y,
                        heading_rad=math.radians(heading_deg),
                        size_m=(length, width),
                        rgb=(red, green, blue),
                        curl=float(c.get("curl", 0.0)),
                    )
                )
            sx, sy = (float(v) for v in data["size_m"])
            return cls(
                size_m=(sx, sy),
                floor=FloorKind(data["floor"]),
                seed=int(data["seed"]),
                routes=tuple(routes),
                clutter=tuple(clutter),
                geometry=geometry,
            )
        except SiteError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise SiteError(f"site: malformed entry ({exc.__class__.__name__}: {exc})") from None


def save_site(site: Site, path: str | Path) -> None:
    Path(path).write_text(yaml.safe_dump(site.to_dict(), sort_keys=False), encoding="utf-8")


def load_site(path: str | Path) -> Site:
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SiteError(f"{p}: cannot read site file ({exc.strerror})") from None
    except yaml.YAMLError:
        raise SiteError(f"{p}: not valid YAML") from None
    if not isinstance(data, dict):
        raise SiteError(f"{p}: top level must be a mapping")
    return Site.from_dict(data)
