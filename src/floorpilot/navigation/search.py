"""Step 4 of the paper: what to do when no forward pattern is in view.

Two stages, as the paper's experiments settled them:

- **hemisphere sweep** (Step 4(ii), equations (18)–(19)): the camera pans by relative steps
  θ_Right = θ_search·SR_T + θ_search and θ_Left = −θ_search·SR_T − θ_search, alternating, so it
  looks at ±θ_search, ±2·θ_search, … up to ±θ_Max about the heading. The paper's text has two
  slips, corrected here: the sweep runs *while* SR_T < 2·θ_Max/θ_search (it prints "diamond
  when SR_T is smaller than 6"), and Case 2 increments SR_T (it prints SR_Z). The paper's
  clockwise-positive angles are turned into our counter-clockwise convention, so the first
  look (SR_T = 0, equation (19)) is to the left: +θ_search.
- **diamond path finding** (Step 4(i)): with the camera back at 0, the robot steps off its
  line and looks again — right 45° for M, left 90° for 2M·sin 45°, right 45° for M — each time
  turning back to its original heading, so the three stops sit right, left and ahead of the
  line (Fig. 6.20). The paper's earlier **zig-zag** (Fig. 6.19) is kept for comparison: legs
  at −45°/+45° across the line, which leave a wedge on either side unseen.

All functions are pure; angles radians, counter-clockwise positive, distances metres.
"""

from __future__ import annotations

import math

from floorpilot.navigation.commands import Command, Move, Pan, Rotate

__all__ = [
    "diamond_leg",
    "search_leg",
    "sweep_increments_rad",
    "sweep_pans_rad",
    "zigzag_leg",
]

_QUARTER = math.pi / 4


def sweep_increments_rad(theta_search_rad: float, theta_max_rad: float) -> tuple[float, ...]:
    """The relative camera turns of equations (18)–(19) for SR_T = 0, 1, …, in our CCW sign.

    SR_T even: θ_Left = −θ_search·SR_T − θ_search (paper sign; + left here);
    SR_T odd: θ_Right = θ_search·SR_T + θ_search (− here). The sweep ends when the next look
    would exceed θ_Max, i.e. after 2·⌊θ_Max/θ_search⌋ looks."""
    if not (theta_search_rad > 0 and theta_max_rad > 0):
        raise ValueError("theta_search_rad and theta_max_rad must be > 0")
    n_looks = 2 * math.floor(theta_max_rad / theta_search_rad + 1e-9)
    out = []
    for sr_t in range(n_looks):
        paper = (
            theta_search_rad * sr_t + theta_search_rad  # (18), clockwise in the paper
            if sr_t % 2
            else -theta_search_rad * sr_t - theta_search_rad  # (19)
        )
        out.append(-paper)  # paper clockwise-positive → ours counter-clockwise-positive
    return tuple(out)


def sweep_pans_rad(theta_search_rad: float, theta_max_rad: float) -> tuple[float, ...]:
    """The absolute pans of the sweep: the running sums of `sweep_increments_rad`
    (+θ_s, −θ_s, +2θ_s, −2θ_s, … for the paper's θ_s = 30°, θ_Max = 90°: ±30°, ±60°, ±90°)."""
    pans, at = [], 0.0
    for step in sweep_increments_rad(theta_search_rad, theta_max_rad):
        at += step
        pans.append(at)
    return tuple(pans)


def _leg(turn_rad: float, distance_m: float) -> tuple[Command, ...]:
    """Camera to the origin, turn off the line, drive, turn back to the original heading."""
    return (Pan(0.0), Rotate(turn_rad), Move(distance_m), Rotate(-turn_rad))


def diamond_leg(sr_z: int, step_m: float) -> tuple[Command, ...]:
    """Step 4(i), case SR_Z ∈ {0, 1, 2}: the commands of one diamond leg of size M."""
    if sr_z not in (0, 1, 2):
        raise ValueError(f"sr_z: {sr_z!r} must be 0, 1 or 2")
    if not step_m > 0:
        raise ValueError(f"step_m: {step_m!r} must be > 0")
    if sr_z == 1:
        return _leg(2 * _QUARTER, 2 * step_m * math.sin(_QUARTER))
    return _leg(-_QUARTER, step_m)


def zigzag_leg(k: int, step_m: float) -> tuple[Command, ...]:
    """The paper's earlier zig-zag: leg k at −45° (k even) or +45° (k odd) off the line, the
    first of length M (off the line), later ones 2M (across it)."""
    if k < 0:
        raise ValueError(f"k: {k!r} must be ≥ 0")
    if not step_m > 0:
        raise ValueError(f"step_m: {step_m!r} must be > 0")
    return _leg(-_QUARTER if k % 2 == 0 else _QUARTER, step_m if k == 0 else 2 * step_m)


def search_leg(strategy: str, k: int, step_m: float) -> tuple[Command, ...]:
    """Leg `k` (0, 1, …) of the search `strategy` (`hemisphere_diamond` or `zigzag`)."""
    if strategy == "hemisphere_diamond":
        return diamond_leg(k % 3, step_m)
    if strategy == "zigzag":
        return zigzag_leg(k, step_m)
    raise ValueError(f"search: {strategy!r}; allowed: hemisphere_diamond, zigzag")
