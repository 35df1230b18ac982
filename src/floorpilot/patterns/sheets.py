"""Printable pattern sheets: a pattern tiled onto paper at exact 1:1 scale, as PDF or SVG.

The pattern lies at pose (0, 0, 0): x along its axis (outbound for a path pattern), y to its
left, metres. Each sheet shows a *window* of that floor frame, the paper minus its margin. Page
coordinates are mm from the page's bottom-left corner; floor → page is a pure translation,
u = margin + 1000·(x − x0), v = margin + 1000·(y − y0). Consecutive windows overlap by
`overlap_m`, with alignment marks at the same floor points on both sheets. All that is not ink
is thin mid grey, so the detector never takes it for a blob.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

from floorpilot.config import ColourSpec, PatternsConfig
from floorpilot.patterns.layout import Circle, CircleSize, PatternKind, PatternPose, layout_pattern

__all__ = [
    "PAPER_SIZES_MM",
    "CirclePlacement",
    "Joint",
    "Orientation",
    "Paper",
    "Sheet",
    "SheetFormat",
    "SheetPlan",
    "Window",
    "circle_placements",
    "parse_paper",
    "plan_sheets",
    "render_sheets",
    "sheet_paths",
]

SheetFormat = Literal["pdf", "svg"]


class Paper(StrEnum):
    A4 = "A4"
    A3 = "A3"
    A2 = "A2"
    LETTER = "letter"
    TABLOID = "tabloid"


PAPER_SIZES_MM: MappingProxyType[Paper, tuple[float, float]] = MappingProxyType(
    {
        Paper.A4: (210.0, 297.0),
        Paper.A3: (297.0, 420.0),
        Paper.A2: (420.0, 594.0),
        Paper.LETTER: (215.9, 279.4),
        Paper.TABLOID: (279.4, 431.8),
    }
)  # (short, long side), mm


class Orientation(StrEnum):
    LANDSCAPE = "landscape"  # pattern axis along the paper's long side
    PORTRAIT = "portrait"  # pattern axis along the short side (fewer sheets on small paper)


_EPS_M = 1e-9
_LINE_PT = 0.4  # every non-ink line
_TEXT_GREY = (0.45, 0.45, 0.45)  # value 115/255: far above the black ink's v_max, no hue
_LINE_GREY = (0.58, 0.58, 0.58)
_LABEL_H_MM = 24.0  # label block: title, sizes, print note, joins, scale bar + arrow
_CLEAR_MM = 3.0  # clearance between grey marks/labels and ink
_LABEL_BAND_M = (_LABEL_H_MM + 2 * _CLEAR_MM) / 1000
_ORDER = MappingProxyType(
    {
        PatternKind.PATH: "small → large is outbound",
        PatternKind.HOME: "small · LARGE · small",
        PatternKind.DESTINATION: "LARGE · small · LARGE",
    }
)


def parse_paper(paper: Paper | str) -> Paper:
    """`paper` as a `Paper` (case-insensitive); ValueError naming the allowed sizes."""
    for p in Paper:
        if str(paper).strip().lower() == p.value.lower():
            return p
    raise ValueError(f"paper: {paper!r} is not supported; allowed: {', '.join(Paper)}")


@dataclass(frozen=True)
class Window:
    """An axis-aligned rectangle of the floor frame, m."""

    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float

    def contains_circle(self, c: Circle) -> bool:
        r, e = c.radius_m, _EPS_M
        return (
            self.x0_m - e <= c.x_m - r
            and c.x_m + r <= self.x1_m + e
            and self.y0_m - e <= c.y_m - r
            and c.y_m + r <= self.y1_m + e
        )

    def meets_circle(self, c: Circle) -> bool:
        dx = c.x_m - min(max(c.x_m, self.x0_m), self.x1_m)
        dy = c.y_m - min(max(c.y_m, self.y0_m), self.y1_m)
        return math.hypot(dx, dy) < c.radius_m


@dataclass(frozen=True)
class Sheet:
    """One printed page: its number (1-based, along the axis first), grid cell and window."""

    index: int
    col: int
    row: int
    window: Window


@dataclass(frozen=True)
class Joint:
    """Two sheets that overlap. axis "x": `first`'s right edge over `second`'s left edge;
    "y": `first`'s top edge over `second`'s bottom edge. `marks` (floor m) lie in `strip`."""

    first: int
    second: int
    axis: Literal["x", "y"]
    strip: Window
    marks: tuple[tuple[float, float], ...]

    def edge_of(self, index: int) -> str:
        first_edge, second_edge = ("right", "left") if self.axis == "x" else ("top", "bottom")
        return first_edge if index == self.first else second_edge


@dataclass(frozen=True)
class SheetPlan:
    """How a pattern is tiled onto paper. `page_mm` is (width, height) as drawn."""

    kind: PatternKind
    paper: Paper
    orientation: Orientation
    page_mm: tuple[float, float]
    margin_m: float
    overlap_m: float
    circles: tuple[Circle, ...]
    sheets: tuple[Sheet, ...]
    joints: tuple[Joint, ...]

    @property
    def n_sheets(self) -> int:
        return len(self.sheets)

    def to_page_mm(self, sheet: Sheet, x_m: float, y_m: float) -> tuple[float, float]:
        """Floor point → page mm from the bottom-left corner of `sheet`'s page."""
        w = sheet.window
        return (1000 * (self.margin_m + x_m - w.x0_m), 1000 * (self.margin_m + y_m - w.y0_m))

    def joints_of(self, index: int) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if index in (j.first, j.second))


@dataclass(frozen=True)
class CirclePlacement:
    """Where a circle of the plan lands on one sheet; `whole` when no sheet edge cuts it."""

    sheet: int
    circle: int  # index into SheetPlan.circles
    size: CircleSize
    centre_mm: tuple[float, float]  # from the page's bottom-left corner (may lie off the page)
    diameter_mm: float
    whole: bool


def _tile_count(length_m: float, window_m: float, overlap_m: float) -> int:
    fits = length_m <= window_m + _EPS_M
    return 1 if fits else math.ceil((length_m - overlap_m) / (window_m - overlap_m) - _EPS_M)


def _spans(
    lo_m: float, hi_m: float, window_m: float, overlap_m: float, n: int
) -> list[tuple[float, float]]:
    """`n` windows of `window_m` overlapping by `overlap_m`, centred on [lo, hi]."""
    start = (lo_m + hi_m) / 2 - (n * window_m - (n - 1) * overlap_m) / 2
    step = window_m - overlap_m
    return [(start + i * step, start + i * step + window_m) for i in range(n)]


def _free(lo: float, hi: float, blocked: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Parts of [lo, hi] outside every blocked interval, in order."""
    out, at = [], lo
    for a, b in sorted(blocked):
        if a > at:
            out.append((at, min(a, hi)))
        at = max(at, b)
    out.append((at, hi))
    return [(a, b) for a, b in out if b > a]


def _mark_arm_m(overlap_m: float) -> float:
    return min(0.006, overlap_m / 2 - 0.004)


def _joint_marks(
    strip: Window, axis: str, circles: tuple[Circle, ...], overlap_m: float
) -> tuple[tuple[float, float], ...]:
    """Alignment marks on the strip's centre line, clear of ink: its two outermost free spots."""
    arm, clear = _mark_arm_m(overlap_m), _CLEAR_MM / 1000
    x0, y0, x1, y1 = strip.x0_m, strip.y0_m, strip.x1_m, strip.y1_m
    fixed, lo, hi = ((x0 + x1) / 2, y0, y1) if axis == "x" else ((y0 + y1) / 2, x0, x1)
    lo, hi = lo + arm + clear, hi - arm - clear
    n = max(2, int((hi - lo) / 0.0005) + 1)
    ts = [lo + (hi - lo) * i / (n - 1) for i in range(n)]
    pts = [(fixed, t) if axis == "x" else (t, fixed) for t in ts]
    free = [
        p for p in pts if all(math.dist(p, c.centre_m) >= c.radius_m + arm + clear for c in circles)
    ] or pts
    return (free[0], free[-1]) if free[0] != free[-1] else (free[0],)


def plan_sheets(
    kind: PatternKind,
    geometry: PatternsConfig,
    paper: Paper | str,
    *,
    margin_m: float = 0.010,
    overlap_m: float = 0.03,
) -> SheetPlan:
    """Tile `kind`'s circles plus a label band onto as few sheets of `paper` as possible:
    landscape (axis along the long side) unless portrait needs fewer sheets."""
    kind, paper = PatternKind(kind), parse_paper(paper)
    short_mm, long_mm = PAPER_SIZES_MM[paper]
    if not 0 <= margin_m < short_mm / 4000:
        raise ValueError(f"margin_m: {margin_m:g} must lie in [0, {short_mm / 4000:g}) m")
    circles = layout_pattern(
        kind, PatternPose(0.0, 0.0, 0.0), geometry, next(iter(geometry.colours))
    ).circles
    r_max = max(c.radius_m for c in circles)
    content = Window(
        min(c.x_m - c.radius_m for c in circles),
        -r_max - _LABEL_BAND_M,
        max(c.x_m + c.radius_m for c in circles),
        r_max,
    )
    options = []  # (sheets, orientation, ...): min() prefers landscape ("l" < "p") on a tie
    for orientation, along_mm, across_mm in (
        (Orientation.LANDSCAPE, long_mm, short_mm),
        (Orientation.PORTRAIT, short_mm, long_mm),
    ):
        w_along, w_across = along_mm / 1000 - 2 * margin_m, across_mm / 1000 - 2 * margin_m
        if not 0.015 <= overlap_m < min(w_along, w_across) / 2:
            raise ValueError(
                f"overlap_m: {overlap_m:g} must lie in "
                f"[0.015, {min(w_along, w_across) / 2:g}) m for {paper}"
            )
        n_along = _tile_count(content.x1_m - content.x0_m, w_along, overlap_m)
        n_across = _tile_count(content.y1_m - content.y0_m, w_across, overlap_m)
        options.append(
            (
                n_along * n_across,
                orientation,
                along_mm,
                across_mm,
                n_along,
                n_across,
                w_along,
                w_across,
            )
        )
    _, orientation, along_mm, across_mm, n_along, n_across, w_along, w_across = min(options)
    xs = _spans(content.x0_m, content.x1_m, w_along, overlap_m, n_along)
    ys = _spans(content.y0_m, content.y1_m, w_across, overlap_m, n_across)
    sheets = tuple(
        Sheet(r * n_along + c + 1, c, r, Window(xs[c][0], ys[r][0], xs[c][1], ys[r][1]))
        for r in range(n_across)
        for c in range(n_along)
    )
    pairs: list[tuple[Sheet, Sheet, Literal["x", "y"]]] = [
        (s, t, "x") for s, t in itertools.pairwise(sheets) if t.row == s.row
    ]
    pairs += [(s, t, "y") for s, t in zip(sheets, sheets[n_along:], strict=False)]
    joints = []
    for s, t, axis in pairs:
        a, b = s.window, t.window
        strip = Window(
            max(a.x0_m, b.x0_m), max(a.y0_m, b.y0_m), min(a.x1_m, b.x1_m), min(a.y1_m, b.y1_m)
        )
        joints.append(
            Joint(s.index, t.index, axis, strip, _joint_marks(strip, axis, circles, overlap_m))
        )
    return SheetPlan(
        kind,
        paper,
        orientation,
        (along_mm, across_mm),
        margin_m,
        overlap_m,
        circles,
        sheets,
        tuple(joints),
    )


def circle_placements(plan: SheetPlan) -> tuple[tuple[CirclePlacement, ...], ...]:
    """Per sheet, every circle that shows on it: page centre (mm), diameter (mm), whole or cut."""
    return tuple(
        tuple(
            CirclePlacement(
                s.index,
                i,
                c.size,
                plan.to_page_mm(s, c.x_m, c.y_m),
                1000 * c.diameter_m,
                s.window.contains_circle(c),
            )
            for i, c in enumerate(plan.circles)
            if s.window.meets_circle(c)
        )
        for s in plan.sheets
    )


def sheet_paths(path: str | Path, n_sheets: int, fmt: SheetFormat) -> list[Path]:
    """Files `render_sheets` writes: one PDF; SVG `path` or `stem-1.svg`, `stem-2.svg`, ..."""
    p = Path(path)
    return (
        [p]
        if fmt == "pdf" or n_sheets == 1
        else [p.with_name(f"{p.stem}-{i}{p.suffix or '.svg'}") for i in range(1, n_sheets + 1)]
    )


def _colour_spec(geometry: PatternsConfig, colour: str) -> ColourSpec:
    if colour not in geometry.colours:
        allowed = ", ".join(geometry.colours)
        raise ValueError(f"colour: {colour!r} is not configured; allowed: {allowed}")
    return geometry.colours[colour]


def render_sheets(
    kind: PatternKind,
    colour: str,
    geometry: PatternsConfig,
    paper: Paper | str,
    path: str | Path,
    *,
    fmt: SheetFormat = "pdf",
    margin_m: float = 0.010,
    overlap_m: float = 0.03,
) -> list[Path]:
    """Write the sheets of a `colour` `kind` pattern as vector PDF (one file, a page per sheet)
    or SVG (a file per sheet), exact 1:1 scale. Returns the files written."""
    if fmt not in ("pdf", "svg"):
        raise ValueError(f"fmt: {fmt!r} is not supported; allowed: pdf, svg")
    spec = _colour_spec(geometry, colour)
    plan = plan_sheets(kind, geometry, paper, margin_m=margin_m, overlap_m=overlap_m)
    paths = sheet_paths(path, plan.n_sheets, fmt)
    import matplotlib
    from matplotlib.backends.backend_pdf import PdfPages

    with matplotlib.rc_context(
        {
            "pdf.fonttype": 42,
            "svg.fonttype": "path",
            "svg.hashsalt": "floorpilot",
            "font.family": "DejaVu Sans",
        }
    ):
        figures = [_draw_sheet(plan, s, colour, spec, geometry) for s in plan.sheets]
        if fmt == "pdf":
            with PdfPages(
                paths[0],
                metadata={
                    "Creator": "floorpilot",
                    "CreationDate": None,
                    "Title": f"floorpilot {plan.kind} {colour}",
                },
            ) as pdf:
                for fig in figures:
                    pdf.savefig(fig)
        else:
            for fig, p in zip(figures, paths, strict=True):
                fig.savefig(p, format="svg", metadata={"Date": None})
                _svg_size_in_mm(p, *plan.page_mm)
    return paths


def _svg_size_in_mm(path: Path, width_mm: float, height_mm: float) -> None:
    """matplotlib writes the size in pt; say it in mm (the viewBox stays in pt: 1:1 holds)."""
    text = re.sub(
        r'width="[\d.]+pt" height="[\d.]+pt"',
        f'width="{width_mm:g}mm" height="{height_mm:g}mm"',
        path.read_text(encoding="utf-8"),
        count=1,
    )
    path.write_text(text, encoding="utf-8")


def _fmt_mm(length_m: float) -> str:
    return f"{1000 * length_m:.1f}".removesuffix(".0")


def _draw_sheet(
    plan: SheetPlan, sheet: Sheet, colour: str, spec: ColourSpec, geometry: PatternsConfig
) -> Any:
    from matplotlib import patches
    from matplotlib.figure import Figure

    w_mm, h_mm = plan.page_mm
    fig = Figure(figsize=(w_mm / 25.4, h_mm / 25.4))
    fig.patch.set_visible(False)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))  # the whole page: data units are page mm
    ax.set(xlim=(0.0, w_mm), ylim=(0.0, h_mm), aspect="equal")
    ax.set_axis_off()
    win, clear_m = sheet.window, _CLEAR_MM / 1000

    def mm(x_m: float, y_m: float) -> tuple[float, float]:
        return plan.to_page_mm(sheet, x_m, y_m)

    def line(pts: list[tuple[float, float]], **kw: Any) -> None:
        ax.plot(
            *zip(*pts, strict=True),
            color=_LINE_GREY,
            lw=_LINE_PT,
            zorder=1,
            solid_capstyle="butt",
            **kw,
        )

    def text(at: tuple[float, float], s: str, size: float, **kw: Any) -> None:
        ax.text(*at, s, fontsize=size, color=_TEXT_GREY, zorder=3, **kw)

    m_mm = 1000 * plan.margin_m  # ink is clipped to the printable window
    clip = patches.Rectangle(
        (m_mm, m_mm),
        1000 * (win.x1_m - win.x0_m),
        1000 * (win.y1_m - win.y0_m),
        transform=ax.transData,
    )
    for p in circle_placements(plan)[sheet.index - 1]:
        disc = ax.add_patch(
            patches.Circle(
                p.centre_mm,
                p.diameter_mm / 2,
                linewidth=0,
                zorder=2,
                facecolor=[v / 255 for v in spec.ink_rgb],
                edgecolor="none",
            )
        )
        if not p.whole:
            disc.set_clip_path(clip)

    joints, arm_mm = plan.joints_of(sheet.index), 1000 * _mark_arm_m(plan.overlap_m)
    for j in joints:
        along_x = j.axis == "x"

        def floor(t_across: float, t_along: float, along_x: bool = along_x) -> tuple[float, float]:
            """(across the joint line, along it) → floor (x, y); its own inverse."""
            return (t_across, t_along) if along_x else (t_along, t_across)

        later = plan.sheets[j.second - 1].window
        at_m = later.x0_m if along_x else later.y0_m  # the joint line: the later sheet's edge
        lo_m, hi_m = (j.strip.y0_m, j.strip.y1_m) if along_x else (j.strip.x0_m, j.strip.x1_m)
        line([mm(*floor(at_m, lo_m)), mm(*floor(at_m, hi_m))], linestyle=(0, (15, 10)))
        near = [(floor(c.x_m, c.y_m), c.radius_m) for c in plan.circles]
        a, b = max(
            _free(
                lo_m,
                hi_m,
                [(q[1] - r, q[1] + r) for q, r in near if at_m - r < q[0] < at_m + 0.004 + r],
            )
            or [(lo_m, hi_m)],
            key=lambda span: span[1] - span[0],
        )
        note = (
            f"overlap · sheet {j.second} lies over here"
            if sheet.index == j.first
            else f"trim here · lay over sheet {j.first}"
        )
        text(
            mm(*floor(at_m + 0.0015, (a + b) / 2)),
            note,
            4.5,
            rotation=90 if along_x else 0,
            ha="left" if along_x else "center",
            va="center" if along_x else "bottom",
        )
        for u, v in (mm(x_m, y_m) for x_m, y_m in j.marks):  # crosshair + small circle
            line([(u - arm_mm, v), (u + arm_mm, v)])
            line([(u, v - arm_mm), (u, v + arm_mm)])
            ax.add_patch(
                patches.Circle(
                    (u, v), arm_mm / 2, fill=False, edgecolor=_LINE_GREY, lw=_LINE_PT, zorder=1
                )
            )
    edges = {j.edge_of(sheet.index): j for j in joints}
    keep_out = plan.overlap_m + clear_m  # the label keeps out of the overlap strips
    x_lo, x_hi = win.x0_m + keep_out * ("left" in edges), win.x1_m - keep_out * ("right" in edges)
    y_lo, y_hi = win.y0_m + keep_out * ("bottom" in edges), win.y1_m - keep_out * ("top" in edges)
    joined = [
        f"{e} edge ↔ sheet {j.first if j.second == sheet.index else j.second}"
        for e, j in edges.items()
    ]

    # label block: the lowest ink-free band across the sheet tall enough, else the tallest
    bands = _free(
        y_lo + clear_m,
        y_hi - clear_m,
        [
            (c.y_m - c.radius_m - clear_m, c.y_m + c.radius_m + clear_m)
            for c in plan.circles
            if x_lo - c.radius_m < c.x_m < x_hi + c.radius_m
        ],
    ) or [(y_lo, y_hi)]
    fits = [b for b in bands if b[1] - b[0] >= _LABEL_H_MM / 1000]
    lo_m, hi_m = fits[0] if fits else max(bands, key=lambda b: b[1] - b[0])
    left, top = mm(x_lo + clear_m, min(hi_m, (lo_m + hi_m) / 2 + _LABEL_H_MM / 2000))
    rows = [
        (
            f"floorpilot · {plan.kind.upper()} pattern · colour {colour} · sheet "
            f"{sheet.index} of {plan.n_sheets} · {plan.paper} {plan.orientation}",
            7.0,
        ),
        (
            f"large Ø {_fmt_mm(geometry.large_diameter_m)} mm · small Ø "
            f"{_fmt_mm(geometry.small_diameter_m)} mm · centres {_fmt_mm(geometry.spacing_m)} "
            f"mm apart · {_ORDER[plan.kind]}",
            5.5,
        ),
        ("Print at 100 % / actual size, no fit-to-page. Check the scale bar below.", 5.5),
    ]
    if joined:
        rows += [
            (f"Joins: {'; '.join(joined)} ({_fmt_mm(plan.overlap_m)} mm overlap).", 5.0),
            (
                "To join: trim the later sheet on its dashed edge line, lay it over the "
                "earlier one, match the ⊕ marks, tape.",
                5.0,
            ),
        ]
    for i, (s, size) in enumerate(rows):
        text((left, top - (0.0 if i == 0 else 1.0 + 3.0 * i)), s, size, ha="left", va="top")
    vb = top - 19.0  # 100 mm scale bar, 10 mm ticks
    line([(left, vb), (left + 100.0, vb)])
    for k in range(11):
        line([(left + 10.0 * k, vb), (left + 10.0 * k, vb + (3.0 if k % 5 == 0 else 1.5))])
    text((left + 50.0, vb - 1.0), "100 mm — check with a ruler", 5.0, ha="center", va="top")
    a0, path = left + 106.0, plan.kind is PatternKind.PATH  # the outbound arrow / the axis
    ax.annotate(
        "",
        xy=(a0 + 16.0, vb + 1.0),
        xytext=(a0, vb + 1.0),
        zorder=1,
        arrowprops={
            "arrowstyle": "-|>" if path else "<|-|>",
            "color": _LINE_GREY,
            "lw": _LINE_PT,
            "shrinkA": 0,
            "shrinkB": 0,
            "mutation_scale": 5,
        },
    )
    text((a0 + 8, vb + 2), "outbound" if path else "pattern axis", 4.5, ha="center", va="bottom")
    return fig
