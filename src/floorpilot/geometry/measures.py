"""The paper's ground measures, equations (1)–(5), and the general signed turn by vectors.

All positions are floor points in the robot frame (x forward, y left), metres; the robot
stands at the origin. Angles are radians, positive counter-clockwise (left). The paper
measures its angles positive to the right; `paper_turn_sign` translates its
clockwise/anticlockwise rule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "PairMeasures",
    "Travel",
    "bearing_rad",
    "ground_distance_m",
    "measure_pair",
    "outbound_turn_eq5_rad",
    "paper_turn_sign",
    "separation_m",
    "theta_r_rad",
    "travel_turn_rad",
    "wrap_angle_rad",
]


class Travel(StrEnum):
    """Direction of travel along a route."""

    OUTBOUND = "outbound"  # home → destination: the arrow small → large points forward
    INBOUND = "inbound"  # destination → home: the arrow large → small points forward


def wrap_angle_rad(angle_rad: float) -> float:
    """Wrap to (-π, π]."""
    wrapped = math.remainder(angle_rad, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


def _xy(point: ArrayLike) -> tuple[float, float]:
    if isinstance(point, tuple) and len(point) == 2:  # a ring's (x, y) floats: no array needed
        x, y = point
        if type(x) is float and type(y) is float:
            return x, y
    arr = np.asarray(point, dtype=np.float64).reshape(-1)
    if arr.shape != (2,):
        raise ValueError(f"expected a floor point (x, y), got shape {np.shape(point)}")
    return float(arr[0]), float(arr[1])


def ground_distance_m(point_xy_m: ArrayLike) -> float:
    """Equations (1)/(2): D = √(Dp² + LD²), depth Dp = x, lateral LD = y."""
    x, y = _xy(point_xy_m)
    return math.hypot(x, y)


def bearing_rad(point_xy_m: ArrayLike) -> float:
    """Equation (3): A = atan(LD / Dp), here CCW-positive and valid in every quadrant."""
    x, y = _xy(point_xy_m)
    return math.atan2(y, x)


def separation_m(a_xy_m: ArrayLike, b_xy_m: ArrayLike) -> float:
    """Equation (4): D_S2L = √(Dp_S2L² + LD_S2L²)."""
    ax, ay = _xy(a_xy_m)
    bx, by = _xy(b_xy_m)
    return math.hypot(bx - ax, by - ay)


def theta_r_rad(d_l_m: float, d_s_m: float, d_s2l_m: float) -> float:
    """Equation (5), law of cosines: the unsigned angle at the large circle between the robot
    and the small circle — the size of the outbound turn after reaching the large circle."""
    if d_l_m <= 0 or d_s2l_m <= 0:
        raise ValueError("theta_r_rad: D_L and D_S2L must be > 0")
    cos_t = (d_s2l_m**2 + d_l_m**2 - d_s_m**2) / (2 * d_s2l_m * d_l_m)
    return math.acos(min(1.0, max(-1.0, cos_t)))


def paper_turn_sign(a_l_rad: float, a_s_rad: float) -> int:
    """Step 5(iv)b: A_L > A_S (paper's right-positive angles) means clockwise.

    With our CCW-positive bearings that reads A_L < A_S → clockwise → −1; otherwise +1.
    """
    return -1 if a_l_rad < a_s_rad else 1


def outbound_turn_eq5_rad(large_xy_m: ArrayLike, small_xy_m: ArrayLike) -> float:
    """The paper's outbound turn: θ_R of equation (5) signed by the paper's rule."""
    d_l = ground_distance_m(large_xy_m)
    d_s = ground_distance_m(small_xy_m)
    d_s2l = separation_m(small_xy_m, large_xy_m)
    sign = paper_turn_sign(bearing_rad(large_xy_m), bearing_rad(small_xy_m))
    return sign * theta_r_rad(d_l, d_s, d_s2l)


def travel_turn_rad(large_xy_m: ArrayLike, small_xy_m: ArrayLike, travel: Travel) -> float:
    """General signed turn after driving straight to the large circle.

    The robot then faces along robot → large circle; it turns to the travel arrow
    (small → large outbound, large → small inbound). Result in (-π, π], CCW positive.
    """
    lx, ly = _xy(large_xy_m)
    sx, sy = _xy(small_xy_m)
    if lx == 0 and ly == 0:
        raise ValueError("travel_turn_rad: the robot already stands on the large circle")
    ax, ay = lx - sx, ly - sy
    if travel is Travel.INBOUND:
        ax, ay = -ax, -ay
    cross = lx * ay - ly * ax
    dot = lx * ax + ly * ay
    return wrap_angle_rad(math.atan2(cross, dot))


@dataclass(frozen=True)
class PairMeasures:
    """Step 5 measures of one large/small circle pair, robot at the origin."""

    d_l_m: float  # D_L, eq. (1)
    d_s_m: float  # D_S, eq. (2)
    a_l_rad: float  # A_L, eq. (3), CCW +
    a_s_rad: float  # A_S, CCW +
    d_s2l_m: float  # D_S2L, eq. (4)
    theta_r_rad: float  # θ_R, eq. (5), unsigned
    turn_rad: float  # signed turn for the given travel direction (vectors)


def measure_pair(large_xy_m: ArrayLike, small_xy_m: ArrayLike, travel: Travel) -> PairMeasures:
    """All Step 5 measures of a pair."""
    d_l = ground_distance_m(large_xy_m)
    d_s = ground_distance_m(small_xy_m)
    d_s2l = separation_m(small_xy_m, large_xy_m)
    return PairMeasures(
        d_l_m=d_l,
        d_s_m=d_s,
        a_l_rad=bearing_rad(large_xy_m),
        a_s_rad=bearing_rad(small_xy_m),
        d_s2l_m=d_s2l,
        theta_r_rad=theta_r_rad(d_l, d_s, d_s2l),
        turn_rad=travel_turn_rad(large_xy_m, small_xy_m, travel),
    )
