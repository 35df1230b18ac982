"""Detection accuracy: recall, precision and measurement errors per light class and floor.

    python benchmarks/detect_accuracy.py [--frames N] [--size WxH] [--write-docs] [--dump DIR]
    python benchmarks/detect_accuracy.py --seeds 2024,7,11,13,17,19 [--write-docs]

Cells: the five light classes × clean and harsh floors, N seeded frames each (default 100;
`benchmarks/_frames.py`: the robot 0.5–2.5 m behind a random pattern, ±15° heading noise,
pan 0 or ±20°), each frame run through floorpilot mode (default) and paper mode. `--size`
renders the same scenes with a camera of that resolution (the same horizontal field of view,
square pixels: a 16:9 camera sees a band of the 640×480 view); floorpilot mode searches
frames taller than `detector.work_height_px` reduced to it. `--seeds` runs floorpilot mode
alone on each seed's 640×480 frames and tabulates every goal per seed and pooled.

Ground truth (from the renderer, in the robot frame):

* a truth pattern is *expected* when it is fully in view and its small circle(s) cover at
  least ``detector.t_min_area_px`` pixels (the rim projected with the camera model, shoelace
  area, as `floorpilot.geometry.coverage.circle_image`) at the resolution floorpilot mode
  searches (`expected_min_area_px`);
* a detection is *correct* when its kind and colour match an expected pattern whose
  reference circle lies within max(0.1 m, 5 % of its range) of the detected `position_m`;
  detections and expected patterns are paired one to one, nearest first;
* a detection that matches (kind, colour, tolerance) only a pattern that is partly in view
  or too small to be expected is *neutral*: neither a true nor a false positive; so is a
  path detection flagged `partial` (its line runs out of the image) whose two circles are
  two circles of a home or destination of its colour — one frame cannot tell them apart,
  and the flag says so;
* every other detection is a false positive (a second detection of an already matched
  pattern included);
* recall = correct / expected, precision = correct / (detections − neutral).

Errors of correct detections, medians: D_L as % of the true range, A_L in degrees, θ_R
(equation 5, path patterns) in degrees against θ_R of the true circles
(`floorpilot.geometry.measures.theta_r_rad`); "dir ok" is the share of correct path
detections whose travel direction (small circle nearer = outbound) is right, and "turn" the
median error of `turn_rad` against `travel_turn_rad` of the true circles in that direction.

`--dump DIR` writes annotated PNGs of frames where floorpilot mode misses or adds patterns:
expected truth circles green, other truth yellow, missed patterns red, detections magenta.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from _frames import (
    DOC_SECTIONS,
    FrameSet,
    FrameSpec,
    camera_for,
    command_line,
    detector_config,
    detector_version,
    load_frames,
    machine_line,
    md_row,
    pan_deg_of,
    write_doc_section,
)
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

import floorpilot
from floorpilot.geometry.coverage import circle_image
from floorpilot.geometry.measures import Travel, theta_r_rad, travel_turn_rad, wrap_angle_rad
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.sim.truth import PatternTruth, Visibility

MODES = ("floorpilot", "paper")
BRIGHT_CLASSES = ("full", "bright", "medium")
RECALL_GOALS = {"full": 99.0, "bright": 99.0, "medium": 99.0, "dim": 97.0, "dark": 90.0}
PRECISION_GOAL = 99.5
ERROR_GOALS = {"D_L": 1.0, "A_L": 0.5, "θ_R": 2.0}


def tolerance_m(range_m: float) -> float:
    return max(0.1, 0.05 * range_m)


@dataclass
class Cell:
    frames: int = 0
    expected: int = 0
    correct: int = 0
    detections: int = 0
    neutral: int = 0
    false_pos: int = 0
    d_l: list[float] = field(default_factory=list)
    a_l: list[float] = field(default_factory=list)
    theta_r: list[float] = field(default_factory=list)
    turn: list[float] = field(default_factory=list)
    direction_ok: list[bool] = field(default_factory=list)
    ms: list[float] = field(default_factory=list)
    misses: Counter[str] = field(default_factory=Counter)
    fps: Counter[str] = field(default_factory=Counter)
    miss_circles: Counter[str] = field(default_factory=Counter)

    def add(self, other: Cell) -> None:
        for name in ("frames", "expected", "correct", "detections", "neutral", "false_pos"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        for name in ("d_l", "a_l", "theta_r", "turn", "direction_ok", "ms"):
            getattr(self, name).extend(getattr(other, name))
        self.misses.update(other.misses)
        self.fps.update(other.fps)
        self.miss_circles.update(other.miss_circles)

    @property
    def recall(self) -> float:
        return 100.0 * self.correct / self.expected if self.expected else math.nan

    @property
    def precision(self) -> float:
        counted = self.detections - self.neutral
        return 100.0 * self.correct / counted if counted else math.nan


Cells = dict[tuple[str, str, str], Cell]  # (light, floor, mode) -> cell


def small_area_px(p: PatternTruth, camera: Any) -> float:
    """Image area of the pattern's smallest small circle, px."""
    areas = [
        circle_image(camera, c.robot_xy_m[0], c.diameter_m, c.robot_xy_m[1]).area_px
        for c in p.circles
        if c.size is CircleSize.SMALL
    ]
    return min(areas) if areas else 0.0


def truth_measures(p: PatternTruth) -> tuple[float | None, Travel | None, float | None]:
    """θ_R, travel direction and turn of a true path pattern (None for home/destination)."""
    if p.kind is not PatternKind.PATH:
        return None, None, None
    small = next(c for c in p.circles if c.size is CircleSize.SMALL).robot_xy_m
    large = next(c for c in p.circles if c.size is CircleSize.LARGE).robot_xy_m
    d_l, d_s = math.hypot(*large), math.hypot(*small)
    d_s2l = math.hypot(large[0] - small[0], large[1] - small[1])
    travel = Travel.OUTBOUND if d_s < d_l else Travel.INBOUND
    return theta_r_rad(d_l, d_s, d_s2l), travel, travel_turn_rad(large, small, travel)


@dataclass
class FrameOutcome:
    cell: Cell
    missed: list[tuple[PatternTruth, str]]
    false: list[tuple[Any, str]]


def expected_min_area_px(size_px: tuple[int, int]) -> float:
    """The small-circle area, px of frames of `size_px`, that makes a pattern expected: the
    minimum blob size T at the resolution floorpilot mode searches such frames at."""
    det = detector_config(size_px=size_px).detector
    h = size_px[1]
    work_h = h if det.work_height_px <= 0 else min(h, det.work_height_px)
    return det.t_min_area_px * (h / work_h) ** 2


def classify_truth(
    frame: Any, min_area_px: float, size_px: tuple[int, int] = (640, 480)
) -> tuple[list[PatternTruth], list[PatternTruth]]:
    """(expected, seen but not expected) truth patterns of a frame."""
    camera = camera_for(pan_deg_of(frame), size_px)
    expected, other = [], []
    for p in frame.truth.patterns:
        if p.visibility is Visibility.OUT:
            continue
        if p.visibility is Visibility.FULL and small_area_px(p, camera) >= min_area_px:
            expected.append(p)
        else:
            other.append(p)
    return expected, other


def dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def visibility_word(p: PatternTruth) -> str:
    return "partial" if p.visibility is Visibility.PARTIAL else "too small"


def _rim_box(c: Any, camera: Any) -> tuple[float, float, float, float] | None:
    t = np.linspace(0.0, math.tau, 32, endpoint=False)
    r = c.diameter_m / 2
    rim = np.column_stack([c.robot_xy_m[0] + r * np.cos(t), c.robot_xy_m[1] + r * np.sin(t)])
    uv = camera.ground_to_pixel(rim).uv_px
    if not np.all(np.isfinite(uv)):
        return None
    return (
        float(uv[:, 0].min()),
        float(uv[:, 1].min()),
        float(uv[:, 0].max()),
        float(uv[:, 1].max()),
    )


def circle_states(p: PatternTruth, result: Any, camera: Any) -> str:
    """What became of each circle of a missed pattern, from the result's public rejection
    lists: in a pattern, in a rejected grouping (why), a rejected blob (why), or nothing.
    Diagnostic only; tolerant of changes to those lists."""
    out = []
    for c in p.circles:
        box = _rim_box(c, camera)
        state = "not reported"
        if box is not None and c.centre_px is not None:
            u, v = c.centre_px

            def inside(b: Any, u: float = u, v: float = v) -> bool:
                return bool(b[0] - 1 <= u <= b[2] + 1 and b[1] - 1 <= v <= b[3] + 1)

            try:
                if any(
                    inside(dc.bbox_px)
                    for d in result.patterns
                    for dc in d.circles
                    if d.colour == p.route
                ):
                    state = "in other pattern"
                elif any(
                    g.colour == p.route and any(inside(box, *xy) for xy in g.centroids_px)
                    for g in getattr(result, "rejected_groups", ())
                ):
                    g = next(
                        g
                        for g in result.rejected_groups
                        if g.colour == p.route and any(inside(box, *xy) for xy in g.centroids_px)
                    )
                    state = f"group {g.reason.value}"
                else:
                    rb = next(
                        (
                            r
                            for r in getattr(result, "rejected_blobs", ())
                            if r.blob.colour == p.route and inside(r.blob.bbox_px)
                        ),
                        None,
                    )
                    if rb is not None:
                        state = f"blob {rb.reason.value}"
            except (AttributeError, TypeError, ValueError):
                state = "?"
        out.append(f"{c.size.value} {state}")
    return ", ".join(out)


def _honest_partial(d: Any, truths: list[PatternTruth]) -> bool:
    """A path detection flagged `partial` whose two circles are two circles of a home or
    destination of its colour: one frame cannot tell them apart, and the flag says so."""
    if not getattr(d, "partial", False):
        return False
    for p in truths:
        if p.route != d.colour or p.kind is PatternKind.PATH:
            continue
        tol = tolerance_m(math.hypot(*p.robot_xy_m))
        if all(any(dist(c.ground_m, t.robot_xy_m) <= tol for t in p.circles) for c in d.circles):
            return True
    return False


def evaluate(
    result: Any, expected: list[PatternTruth], other: list[PatternTruth], camera: Any
) -> FrameOutcome:
    cell = Cell(frames=1, expected=len(expected), detections=len(result.patterns))
    cell.ms.append(result.time_ms)
    dets = list(result.patterns)
    pairs = []
    for i, d in enumerate(dets):
        for j, p in enumerate(expected):
            if d.kind is p.kind and d.colour == p.route:
                gap = dist(d.position_m, p.robot_xy_m)
                if gap <= tolerance_m(math.hypot(*p.robot_xy_m)):
                    pairs.append((gap, i, j))
    used_d, used_t = set(), set()
    for _, i, j in sorted(pairs):
        if i in used_d or j in used_t:
            continue
        used_d.add(i)
        used_t.add(j)
        d, p = dets[i], expected[j]
        cell.correct += 1
        r = math.hypot(*p.robot_xy_m)
        cell.d_l.append(100.0 * abs(d.d_l_m - r) / r)
        cell.a_l.append(
            abs(
                math.degrees(
                    wrap_angle_rad(d.a_l_rad - math.atan2(p.robot_xy_m[1], p.robot_xy_m[0]))
                )
            )
        )
        theta, travel, turn = truth_measures(p)
        if theta is not None and d.theta_r_rad is not None:
            cell.theta_r.append(abs(math.degrees(d.theta_r_rad - theta)))
        if travel is not None:
            cell.direction_ok.append(d.direction is travel)
            if d.direction is travel and d.turn_rad is not None and turn is not None:
                cell.turn.append(abs(math.degrees(wrap_angle_rad(d.turn_rad - turn))))
    everything = expected + other
    false: list[tuple[Any, str]] = []
    for i, d in enumerate(dets):
        if i in used_d:
            continue
        same = [
            p
            for p in everything
            if p.kind is d.kind
            and p.route == d.colour
            and dist(d.position_m, p.robot_xy_m) <= tolerance_m(math.hypot(*p.robot_xy_m))
        ]
        if any(p in other for p in same) or _honest_partial(d, everything):
            cell.neutral += 1
            continue
        cell.false_pos += 1
        near = min(everything, key=lambda p: dist(d.position_m, p.robot_xy_m), default=None)
        gap = math.inf if near is None else dist(d.position_m, near.robot_xy_m)
        if same:
            why = "duplicate"
        elif near is not None and gap <= tolerance_m(math.hypot(*near.robot_xy_m)):
            state = "" if near in expected else f"{visibility_word(near)} "
            why = f"{state}{near.route} {near.kind.value} seen as {d.colour} {d.kind.value}"
        elif near is not None and near.route == d.colour and gap <= 0.6:
            seen = "" if near.kind is d.kind else f"{near.kind.value} seen as "
            why = f"{seen}{d.colour} {d.kind.value} misplaced (≤ 0.6 m)"
        else:
            why = f"phantom {d.colour} {d.kind.value} (no pattern near)"
        cell.fps[why] += 1
        false.append((d, why))
    missed: list[tuple[PatternTruth, str]] = []
    for j, p in enumerate(expected):
        if j in used_t:
            continue
        r = math.hypot(*p.robot_xy_m)
        near = [d for d in dets if dist(d.position_m, p.robot_xy_m) <= max(0.6, 3 * tolerance_m(r))]
        if any(d.colour == p.route and d.kind is p.kind for d in near):
            why = f"{p.kind.value} found but misplaced"
        elif any(d.colour == p.route for d in near):
            k = next(d.kind.value for d in near if d.colour == p.route)
            why = f"{p.kind.value} seen as {k}"
        else:
            why = f"{p.kind.value} not found"
            cell.miss_circles[f"{p.kind.value}: {circle_states(p, result, camera)}"] += 1
        band = "< 1 m" if r < 1 else "1–2 m" if r < 2 else "2–3 m" if r < 3 else "≥ 3 m"
        cell.misses[f"{why} ({band})"] += 1
        missed.append((p, why))
    return FrameOutcome(cell, missed, false)


def median(xs: list[float]) -> float:
    return statistics.median(xs) if xs else math.nan


def fmt(x: float, digits: int = 2) -> str:
    return "—" if not math.isfinite(x) else f"{x:.{digits}f}"


HEAD = [
    "light",
    "floor",
    "mode",
    "frames",
    "expected",
    "recall %",
    "detections",
    "precision %",
    "FP",
    "neutral",
    "D_L err %",
    "A_L err °",
    "θ_R err °",
    "dir ok %",
    "turn err °",
    "ms",
]


def row(light: str, floor: str, mode: str, c: Cell) -> list[str]:
    direction = 100.0 * sum(c.direction_ok) / len(c.direction_ok) if c.direction_ok else math.nan
    return [
        light,
        floor,
        mode,
        str(c.frames),
        str(c.expected),
        fmt(c.recall, 1),
        str(c.detections),
        fmt(c.precision, 1),
        str(c.false_pos),
        str(c.neutral),
        fmt(median(c.d_l)),
        fmt(median(c.a_l)),
        fmt(median(c.theta_r)),
        fmt(direction, 1),
        fmt(median(c.turn)),
        fmt(median(c.ms)),
    ]


def pooled(
    cells: Cells,
    mode: str,
    light: str | None = None,
    floor: str | None = None,
) -> Cell:
    out = Cell()
    for (lc, fl, m), c in cells.items():
        if m == mode and light in (None, lc) and floor in (None, fl):
            out.add(c)
    return out


@dataclass(frozen=True)
class Goal:
    """One accuracy goal of floorpilot mode, as measured: `light` for a recall or precision
    goal (`metric`), None for a median error."""

    name: str
    value: float
    unit: str
    met: bool
    metric: str
    light: str | None = None


def goal_figures(cells: Cells, lights: list[str]) -> list[Goal]:
    """Every goal of floorpilot mode, measured on `cells` (all floors pooled)."""
    out = []
    for lc in lights:
        total = pooled(cells, "floorpilot", light=lc)
        goal = RECALL_GOALS[lc]
        name = f"recall, {lc}: ≥ {goal:g} %"
        out.append(Goal(name, total.recall, "%", total.recall >= goal, "recall", lc))
        if lc in BRIGHT_CLASSES:
            name = f"precision, {lc}: ≥ {PRECISION_GOAL:g} %"
            ok = total.precision >= PRECISION_GOAL
            out.append(Goal(name, total.precision, "%", ok, "precision", lc))
    allc = pooled(cells, "floorpilot")
    for name, values, unit in (
        ("D_L", allc.d_l, "%"),
        ("A_L", allc.a_l, "°"),
        ("θ_R", allc.theta_r, "°"),
    ):
        m = median(values)
        label = f"median {name} error: ≤ {ERROR_GOALS[name]:g} {unit}"
        out.append(Goal(label, m, unit, m <= ERROR_GOALS[name], name))
    return out


def goals(cells: Cells, floors: list[str], lights: list[str]) -> list[tuple[str, str, bool]]:
    """(goal, measured, met) of every goal; a recall or precision per floor too."""
    out = []
    for g in goal_figures(cells, lights):
        text = f"{fmt(g.value, 2)} {g.unit}"  # two places: 98.96 is not 99
        if g.light is not None:
            per = ", ".join(
                f"{fl} {fmt(getattr(pooled(cells, 'floorpilot', g.light, fl), g.metric), 1)}"
                for fl in floors
            )
            text += f" ({per})"
        out.append((g.name, text, g.met))
    return out


# ---- failure images -----------------------------------------------------------------------


def draw_failure(
    image: np.ndarray,
    frame: Any,
    expected: list[PatternTruth],
    other: list[PatternTruth],
    outcome: FrameOutcome,
    result: Any,
) -> np.ndarray:
    out = image.copy()
    camera = camera_for(pan_deg_of(frame), (image.shape[1], image.shape[0]))
    t = np.linspace(0.0, math.tau, 48, endpoint=False)
    missed = [p for p, _ in outcome.missed]
    for p in expected + other:
        colour = (0, 0, 255) if p in missed else (0, 200, 0) if p in expected else (0, 220, 220)
        for c in p.circles:
            r = c.diameter_m / 2
            rim = np.column_stack(
                [c.robot_xy_m[0] + r * np.cos(t), c.robot_xy_m[1] + r * np.sin(t)]
            )
            uv = camera.ground_to_pixel(rim).uv_px
            if np.all(np.isfinite(uv)):
                cv2.polylines(out, [np.round(uv).astype(np.int32)], True, colour, 1, cv2.LINE_AA)
    for d in result.patterns:
        for c in d.circles:
            u0, v0, u1, v1 = c.bbox_px
            cv2.rectangle(out, (u0, v0), (u1, v1), (255, 0, 255), 1)
        u0, v0 = d.circles[0].bbox_px[:2]
        cv2.putText(
            out,
            f"{d.colour[0]}{d.kind.value[0]} {d.d_l_m:.2f}",
            (u0, max(10, v0 - 3)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (255, 0, 255),
            1,
            cv2.LINE_AA,
        )
    lines = [f"{frame.floor_kind} {frame.light} lux {frame.lux:.0f} pan {pan_deg_of(frame):g}"]
    lines += [
        f"MISS {p.route} {p.kind.value} r={math.hypot(*p.robot_xy_m):.2f}: {w}"
        for p, w in outcome.missed
    ]
    lines += [f"FP {d.colour} {d.kind.value} D_L={d.d_l_m:.2f}: {w}" for d, w in outcome.false]
    for k, text in enumerate(lines):
        cv2.putText(
            out, text, (4, 14 + 14 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 3, cv2.LINE_AA
        )
        cv2.putText(
            out,
            text,
            (4, 14 + 14 * k),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (255, 255, 255),
            1,
            cv2.LINE_AA,
        )
    return out


# ---- output -------------------------------------------------------------------------------


def failure_rows(
    cells: Cells,
    lights: list[str],
    floors: list[str],
    mode: str = "floorpilot",
    top: int = 4,
) -> list[list[str]]:
    rows = []
    for lc in lights:
        for fl in floors:
            c = cells[(lc, fl, mode)]
            misses = "; ".join(f"{n}× {k}" for k, n in c.misses.most_common(top)) or "—"
            fps = "; ".join(f"{n}× {k}" for k, n in c.fps.most_common(top)) or "—"
            circles = "; ".join(f"{n}× {k}" for k, n in c.miss_circles.most_common(top)) or "—"
            rows.append([lc, fl, misses, circles, fps])
    return rows


def markdown(
    cells: Cells,
    lights: list[str],
    floors: list[str],
    per_cell: int,
    argv: list[str],
    wall_s: float,
    floor_kinds: str,
    version: str,
    frames_note: str,
    size_px: tuple[int, int] = (640, 480),
) -> str:
    w, h = size_px
    default = size_px == (640, 480)
    lines = [
        "## Accuracy" if default else f"## Accuracy at {w}×{h}",
        "",
        "```sh",
        command_line("detect_accuracy.py", argv),
        "```",
        "",
    ]
    if not default:
        lines += [
            f"The scenes of the 640×480 table, rendered by a {w}×{h} camera with the same "
            "horizontal field of view and square pixels (a 16:9 camera sees a band of the "
            "640×480 view, at more pixels per degree: the farthest patterns, at the top of "
            "that view, are out of it, so fewer are expected). floorpilot mode searches frames "
            "taller than `detector.work_height_px` reduced to it and reads the camera's grain "
            "at full size; *expected* takes `detector.t_min_area_px` at that resolution; "
            "paper mode searches the frames as they are.",
            "",
        ]
    lines += [
        f"{per_cell} seeded {w}×{h} frames per cell (light class × floor; harsh floors: "
        f"{floor_kinds}), the robot 0.5–2.5 m behind a random pattern, ±15° heading noise, "
        "pan 0 or ±20°. *Expected*: a truth pattern fully in view whose small circle covers "
        "≥ `detector.t_min_area_px` px. *Correct*: kind and colour right and within "
        "max(0.1 m, 5 % of range) of the true reference circle, paired one to one. "
        "Detections that match only a partly visible or too-small real pattern are *neutral* "
        "(neither true nor false positives), and so are path detections flagged `partial` "
        "(the line runs out of the image) that are two circles of a home or destination of "
        "their colour; duplicates are false positives. Recall = correct "
        "/ expected; precision = correct / (detections − neutral). Errors are medians over "
        "correct detections: D_L in % of range, A_L and θ_R (path patterns) in degrees; "
        "dir ok = correct path detections with the right travel direction; turn = signed "
        "turn error where the direction is right; ms = median `FrameResult.time_ms`.",
        "",
        f"Machine: {machine_line()}; {version}. Run time {wall_s:.0f} s; {frames_note}.",
        "",
        md_row(HEAD),
        "|---|---|---|" + "---:|" * (len(HEAD) - 3),
    ]
    for mode in MODES:
        for lc in lights:
            for fl in floors:
                lines.append(md_row(row(lc, fl, mode, cells[(lc, fl, mode)])))
        lines.append(md_row(row("all", "all", mode, pooled(cells, mode))))
    lines += ["", "Goals (floorpilot mode):", "", "| goal | measured | |", "|---|---|---|"]
    for name, value, ok in goals(cells, floors, lights):
        lines.append(f"| {name} | {value} | {'met' if ok else '**missed**'} |")
    lines += [
        "",
        "Where floorpilot mode misses (expected patterns, by true range), what became of the "
        "circles of patterns it did not find at all (from `FrameResult.rejected_blobs` / "
        "`rejected_groups`: a rejected grouping or blob and its reason, `ungrouped` for a "
        "circle of no pattern, a circle used in another pattern, or *not reported*: never "
        "segmented), and what its false positives are (most common "
        "first; *partial* / *too small*: a real pattern that was not expected):",
        "",
        "| light | floor | misses | circles of patterns not found | false positives |",
        "|---|---|---|---|---|",
    ]
    for r in failure_rows(cells, lights, floors):
        lines.append(md_row(r))
    return "\n".join(lines) + "\n"


def measure(
    spec: FrameSpec,
    modes: tuple[str, ...],
    progress: Progress,
    dump: Path | None = None,
    dump_max: int = 4,
) -> tuple[Cells, FrameSet]:
    """Every frame of `spec` through each of `modes`, scored per cell; with `dump`, up to
    `dump_max` annotated failure PNGs of floorpilot mode per cell there."""
    size_px = spec.size_px
    cells = {(lc, fl, m): Cell() for lc in spec.lights for fl in spec.floors for m in modes}
    dumped: Counter[tuple[str, str]] = Counter()
    if dump is not None:
        dump.mkdir(parents=True, exist_ok=True)
    min_area_px = expected_min_area_px(size_px)
    frames = load_frames(spec, progress=progress, quiet=True)
    task = progress.add_task(f"detecting, seed {spec.seed}", total=len(frames))
    for f, image in frames.images():
        expected, other = classify_truth(f, min_area_px, size_px)
        camera = camera_for(pan_deg_of(f), size_px)
        for mode in modes:
            result = floorpilot.detect(image, detector_config(mode, pan_deg_of(f), size_px))
            outcome = evaluate(result, expected, other, camera)
            cells[(f.light, f.floor, mode)].add(outcome.cell)
            bad = outcome.missed or outcome.false
            key = (f.light, f.floor)
            if mode == "floorpilot" and bad and dump and dumped[key] < dump_max:
                dumped[key] += 1
                name = f"{f.light}-{f.floor}-{f.index:05d}.png"
                cv2.imwrite(
                    str(dump / name), draw_failure(image, f, expected, other, outcome, result)
                )
        progress.advance(task)
    return cells, frames


def merged(runs: list[Cells]) -> Cells:
    """The cells of several runs pooled, cell by cell."""
    out: Cells = {}
    for cells in runs:
        for key, c in cells.items():
            out.setdefault(key, Cell()).add(c)
    return out


# Seeds whose frames the detector's changes were studied or tuned on (their misses and false
# detections looked at, thresholds chosen on them): they measure how well it fits what it was
# tuned to. Every other seed is held out: a change chosen may be checked on it, never tuned
# on it; add a seed here once its misses or false detections are studied.
STUDIED_SEEDS = frozenset({2024, 7, 11, 13, 17, 19, 23, 29, 31, 37})


def seeds_table(per_seed: dict[int, Cells], lights: list[str]) -> tuple[list[str], list[list[str]]]:
    """Header and rows: each goal measured on each seed's frames and on all of them pooled
    (and on the held-out ones pooled, where some are studied and some not: `STUDIED_SEEDS`),
    a missed one marked."""
    held_out = [c for s, c in per_seed.items() if s not in STUDIED_SEEDS]
    pools = [merged(list(per_seed.values()))]
    columns = [*(str(s) for s in per_seed), "pooled"]
    if held_out and len(held_out) < len(per_seed):
        pools.append(merged(held_out))
        columns.append("held out, pooled")
    figures = [goal_figures(c, lights) for c in [*per_seed.values(), *pools]]
    rows = []
    for k, g in enumerate(figures[0]):
        cells = []
        for fig in figures:
            text = fmt(fig[k].value, 2)
            cells.append(text if fig[k].met else f"**{text}**")
        rows.append([g.name, *cells])
    return ["goal", *columns], rows


def _seed_list(seeds: list[int]) -> str:
    """'seed 7', 'seeds 7 and 11', 'seeds 7, 11 and 13' (empty for none)."""
    if not seeds:
        return ""
    names = [str(s) for s in seeds]
    if len(names) == 1:
        return f"seed {names[0]}"
    return f"seeds {', '.join(names[:-1])} and {names[-1]}"


def seeds_markdown(
    per_seed: dict[int, Cells],
    lights: list[str],
    per_cell: int,
    argv: list[str],
    wall_s: float,
    version: str,
) -> str:
    """The docs section of `--seeds`: the goals by seed and pooled (`seeds_table`)."""
    head, rows = seeds_table(per_seed, lights)
    pooled = head.index("pooled")
    missed = sum(r[pooled].startswith("**") for r in rows)
    studied = sorted(s for s in per_seed if s in STUDIED_SEEDS)
    held = sorted(s for s in per_seed if s not in STUDIED_SEEDS)
    if "held out, pooled" in head:
        missed_held = sum(r[-1].startswith("**") for r in rows)
        held_text = f"; held out, {missed_held}"
    else:
        held_text = ""
    others = [s for s in studied if s != 2024]
    sources = (
        "Seed 2024's frames (the table above) are those the detector is tuned on; "
        f"{_seed_list(others) or 'no other seed'} {'were' if len(others) > 1 else 'was'} "
        "studied while changing it (misses and false detections looked at, thresholds chosen "
        f"on them); {_seed_list(held) or 'none'} {'are' if len(held) > 1 else 'is'} held out "
        "(a change chosen is checked on them, never tuned on them)."
    )
    lines = [
        "## Accuracy on other seeds",
        "",
        "```sh",
        command_line("detect_accuracy.py", argv),
        "```",
        "",
        "The goals of floorpilot mode measured on the scenes of several seeds "
        f"({per_cell} frames per cell each, 640×480, made as for the table above; paper mode "
        f"not run), and on all of them pooled. {sources} A goal missed is in bold: pooled, "
        f"{missed} of {len(rows)} goals are missed{held_text}.",
        "",
        f"Machine: {machine_line()}; {version}. Run time {wall_s:.0f} s.",
        "",
        md_row(head),
        "|---|" + "---:|" * (len(head) - 1),
    ]
    lines += [md_row(r) for r in rows]
    return "\n".join(lines) + "\n"


def main_seeds(seeds: list[int], args: argparse.Namespace, console: Console, version: str) -> None:
    """`--seeds`: the goals on each seed's frames and pooled (floorpilot mode only)."""
    t0 = time.perf_counter()
    per_seed: dict[int, Cells] = {}
    lights: list[str] = []
    with Progress(console=console) as progress:
        for seed in seeds:
            spec = FrameSpec(frames_per_cell=args.frames, seed=seed)
            lights = list(spec.lights)
            per_seed[seed], _ = measure(spec, ("floorpilot",), progress)
    wall = time.perf_counter() - t0
    head, rows = seeds_table(per_seed, lights)
    table = Table(title=f"floorpilot mode goals by seed, {args.frames} frames per cell, 640×480")
    for h in head:
        table.add_column(h, justify="left" if h == "goal" else "right")
    for r in rows:
        table.add_row(*(c.replace("**", "[red]", 1).replace("**", "[/red]", 1) for c in r))
    console.print(table)
    console.print(f"run time {wall:.0f} s")
    if args.write_docs:
        write_doc_section(
            "detect_accuracy_seeds",
            seeds_markdown(per_seed, lights, args.frames, sys.argv[1:], wall, version),
        )
        console.print("wrote docs/detection-benchmarks.md (detect_accuracy_seeds section)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100, help="frames per cell")
    parser.add_argument("--seed", type=int, default=None, help="the scenes' seed (2024)")
    parser.add_argument(
        "--seeds",
        default=None,
        help="comma-separated seeds (e.g. 2024,7,11,13,17,19): each goal on each seed's frames and "
        "pooled, floorpilot mode only, 640×480",
    )
    parser.add_argument("--write-docs", action="store_true", help="refresh the docs section")
    parser.add_argument("--dump", type=Path, default=None, help="folder for failure PNGs")
    parser.add_argument("--dump-max", type=int, default=4, help="failure PNGs per cell")
    parser.add_argument("--size", default="640x480", help="camera resolution WxH")
    args = parser.parse_args()
    try:
        width, height = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        parser.error(f"--size: {args.size!r} is not WxH, e.g. 1920x1080")
    if width <= 0 or height <= 0:
        parser.error(f"--size: {args.size!r} must be positive")
    size_px = (width, height)
    seeds = None
    if args.seeds is not None:
        if size_px != (640, 480) or args.dump is not None:
            parser.error("--seeds: measured at 640x480 without --dump (run one --seed for those)")
        try:
            seeds = [int(v) for v in args.seeds.split(",")]
        except ValueError:
            parser.error(f"--seeds: {args.seeds!r} is not a comma-separated list of integers")
        if len(set(seeds)) != len(seeds):
            parser.error(f"--seeds: {args.seeds!r} repeats a seed")
        if args.seed is not None:
            parser.error("--seed and --seeds: give one")
    section = "detect_accuracy" + ("" if size_px == (640, 480) else f"_{width}x{height}")
    if args.write_docs and section not in DOC_SECTIONS:
        parser.error(f"--write-docs: the benchmarks page has no section for {args.size}")
    console = Console(width=max(Console().width, 200))
    cv2.setNumThreads(1)
    version = detector_version()  # the sources imported now are the ones measured
    console.print(version)
    if seeds is not None:
        main_seeds(seeds, args, console, version)
        return
    t0 = time.perf_counter()
    seed = 2024 if args.seed is None else args.seed
    spec = FrameSpec(frames_per_cell=args.frames, seed=seed, size_px=size_px)
    lights, floors = list(spec.lights), list(spec.floors)
    with Progress(console=console) as progress:
        cells, frames = measure(spec, MODES, progress, args.dump, args.dump_max)
    wall = time.perf_counter() - t0
    kinds = sorted({f.floor_kind for f in frames.frames if f.floor == "harsh"})
    table = Table(title=f"detection accuracy, {args.frames} frames per cell, {width}×{height}")
    for h in HEAD:
        table.add_column(h, justify="left" if h in ("light", "floor", "mode") else "right")
    for mode in MODES:
        for lc in lights:
            for fl in floors:
                table.add_row(*row(lc, fl, mode, cells[(lc, fl, mode)]))
        table.add_row(*row("all", "all", mode, pooled(cells, mode)))
        table.add_section()
    console.print(table)
    for name, value, ok in goals(cells, floors, lights):
        console.print(f"goal {name}: {value} — {'[green]met' if ok else '[red]missed'}")
    fails = Table(title="floorpilot mode: misses (by true range) and false positives")
    for h in ("light", "floor", "misses", "circles of patterns not found", "false positives"):
        fails.add_column(h)
    for r in failure_rows(cells, lights, floors):
        fails.add_row(*r)
    console.print(fails)
    console.print(f"run time {wall:.0f} s; {frames.describe()}")
    if args.write_docs:
        write_doc_section(
            section,
            markdown(
                cells,
                lights,
                floors,
                args.frames,
                sys.argv[1:],
                wall,
                ", ".join(kinds),
                version,
                frames.describe(),
                size_px,
            ),
        )
        console.print(f"wrote docs/detection-benchmarks.md ({section} section)")


if __name__ == "__main__":
    main()
