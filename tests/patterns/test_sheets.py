"""Printable sheets, measured back from the files: pymupdf vectors and rasterised ink."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pymupdf
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import PatternsConfig, load_config
from floorpilot.patterns.layout import PatternKind
from floorpilot.patterns.sheets import (
    Paper,
    SheetPlan,
    circle_placements,
    parse_paper,
    plan_sheets,
    render_sheets,
)

MM_PER_PT = 25.4 / 72
GEOMETRY = PatternsConfig()


def ink_of(colour: str, geometry: PatternsConfig = GEOMETRY) -> tuple[int, int, int]:
    return geometry.colours[colour].ink_rgb


def is_ink(fill: Any, ink: tuple[int, int, int]) -> bool:
    return fill is not None and all(abs(f * 255 - i) <= 0.6 for f, i in zip(fill, ink, strict=True))


def page_mm(page: Any) -> tuple[float, float]:
    return page.rect.width * MM_PER_PT, page.rect.height * MM_PER_PT


def to_page_mm(page: Any, x_pt: float, y_pt: float) -> tuple[float, float]:
    """pymupdf points (origin top-left, y down) → mm from the bottom-left corner."""
    return x_pt * MM_PER_PT, (page.rect.height - y_pt) * MM_PER_PT


def to_floor_m(plan: SheetPlan, index: int, u_mm: float, v_mm: float) -> tuple[float, float]:
    w = plan.sheets[index - 1].window
    return w.x0_m + u_mm / 1000 - plan.margin_m, w.y0_m + v_mm / 1000 - plan.margin_m


def ink_mask(pix: Any, ink: tuple[int, int, int], tol: int = 40) -> np.ndarray:
    img = np.frombuffer(pix.samples, np.uint8).reshape(pix.height, pix.width, pix.n)[..., :3]
    return np.all(np.abs(img.astype(np.int16) - np.array(ink)) <= tol, axis=2)


@pytest.fixture(scope="module")
def pdfs(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str, str], Path]:
    out = tmp_path_factory.mktemp("sheets")
    jobs = [
        ("path", "red", "A3"),
        ("home", "green", "A3"),
        ("destination", "blue", "A3"),
        ("path", "black", "A4"),
    ]
    made = {}
    for kind, colour, paper in jobs:
        (path,) = render_sheets(
            PatternKind(kind), colour, GEOMETRY, paper, out / f"{kind}_{colour}_{paper}.pdf"
        )
        made[(kind, colour, paper)] = path
    return made


@pytest.mark.parametrize(
    ("kind", "paper", "n_sheets", "orientation"),
    [
        ("path", "A3", 1, "landscape"),
        ("home", "A3", 2, "landscape"),
        ("destination", "A3", 2, "landscape"),
        # a Ø200 mm circle does not fit across A4's 190 mm printable width, so the axis runs
        # along the short side: 400 mm in 190 mm windows overlapping by 30 mm → 3 sheets
        ("path", "A4", 3, "portrait"),
        ("path", "tabloid", 1, "landscape"),
        ("destination", "A2", 2, "landscape"),
    ],
)
def test_sheet_counts(kind: str, paper: str, n_sheets: int, orientation: str) -> None:
    plan = plan_sheets(PatternKind(kind), GEOMETRY, paper)
    assert (plan.n_sheets, plan.orientation.value) == (n_sheets, orientation)
    assert len(plan.joints) == n_sheets - 1
    assert all(len(j.marks) >= 2 for j in plan.joints)


def test_windows_tile_the_printable_area_with_the_overlap() -> None:
    plan = plan_sheets(PatternKind.DESTINATION, GEOMETRY, Paper.A3)
    w_mm, h_mm = plan.page_mm
    assert (w_mm, h_mm) == (420.0, 297.0)
    for s in plan.sheets:
        assert (s.window.x1_m - s.window.x0_m) * 1000 == pytest.approx(w_mm - 20)
        assert (s.window.y1_m - s.window.y0_m) * 1000 == pytest.approx(h_mm - 20)
    a, b = plan.sheets
    assert (a.window.x1_m - b.window.x0_m) == pytest.approx(0.03)


@settings(max_examples=60, deadline=None)
@given(
    large=st.floats(0.05, 0.45),
    ratio=st.floats(0.2, 0.9),
    extra=st.floats(0.001, 0.3),
    kind=st.sampled_from(list(PatternKind)),
    paper=st.sampled_from(list(Paper)),
)
def test_plan_covers_every_circle(
    large: float, ratio: float, extra: float, kind: PatternKind, paper: Paper
) -> None:
    small = large * ratio
    geometry = PatternsConfig(
        large_diameter_m=large, small_diameter_m=small, spacing_m=(large + small) / 2 + extra
    )
    plan = plan_sheets(kind, geometry, paper)
    for c in plan.circles:  # every rim point lies in some window
        for x, y in c.rim_m(36):
            assert any(
                s.window.x0_m - 1e-9 <= x <= s.window.x1_m + 1e-9
                and s.window.y0_m - 1e-9 <= y <= s.window.y1_m + 1e-9
                for s in plan.sheets
            )
    for j in plan.joints:
        for x, y in j.marks:
            assert j.strip.x0_m <= x <= j.strip.x1_m
            assert j.strip.y0_m <= y <= j.strip.y1_m


def test_pdf_page_size_and_circles_from_vectors(pdfs: dict[tuple[str, str, str], Path]) -> None:
    doc = pymupdf.open(pdfs[("path", "red", "A3")])
    assert doc.page_count == 1
    page = doc[0]
    assert sorted(page_mm(page)) == [pytest.approx(297.0, abs=0.1), pytest.approx(420.0, abs=0.1)]
    discs = [d for d in page.get_drawings() if is_ink(d.get("fill"), ink_of("red"))]
    assert len(discs) == 2
    sizes = sorted((d["rect"].width * MM_PER_PT, d["rect"].height * MM_PER_PT) for d in discs)
    assert sizes[0] == (pytest.approx(100.0, abs=0.5), pytest.approx(100.0, abs=0.5))
    assert sizes[1] == (pytest.approx(200.0, abs=0.5), pytest.approx(200.0, abs=0.5))
    (u0, v0), (u1, v1) = sorted(
        to_page_mm(page, (d["rect"].x0 + d["rect"].x1) / 2, (d["rect"].y0 + d["rect"].y1) / 2)
        for d in discs
    )
    assert math.hypot(u1 - u0, v1 - v0) == pytest.approx(250.0, abs=0.5)
    assert v1 == pytest.approx(v0, abs=0.01)  # the axis runs along the page
    plan = plan_sheets(PatternKind.PATH, GEOMETRY, "A3")
    placed = sorted(p.centre_mm for p in circle_placements(plan)[0])
    assert placed[0] == (pytest.approx(u0, abs=0.1), pytest.approx(v0, abs=0.1))
    assert placed[1] == (pytest.approx(u1, abs=0.1), pytest.approx(v1, abs=0.1))


def test_rasterised_ink_has_the_right_diameters_and_spacing(
    pdfs: dict[tuple[str, str, str], Path],
) -> None:
    dpi = 254  # 10 px per mm
    page = pymupdf.open(pdfs[("path", "red", "A3")])[0]
    pix = page.get_pixmap(dpi=dpi)
    mask = ink_mask(pix, ink_of("red"))
    n, _, stats, centroids = cv2.connectedComponentsWithStats(mask.astype(np.uint8), 8)
    blobs = sorted(range(1, n), key=lambda k: stats[k, cv2.CC_STAT_AREA])
    assert len(blobs) == 2
    px_mm = 25.4 / dpi
    diameters = [2 * math.sqrt(stats[k, cv2.CC_STAT_AREA] / math.pi) * px_mm for k in blobs]
    assert diameters == [pytest.approx(100.0, abs=0.5), pytest.approx(200.0, abs=0.5)]
    widths = [stats[k, cv2.CC_STAT_WIDTH] * px_mm for k in blobs]
    assert widths == [pytest.approx(100.0, abs=0.5), pytest.approx(200.0, abs=0.5)]
    spacing = np.linalg.norm(centroids[blobs[1]] - centroids[blobs[0]]) * px_mm
    assert spacing == pytest.approx(250.0, abs=0.5)
    img = np.frombuffer(pix.samples, np.uint8).reshape(pix.height, pix.width, pix.n)[..., :3]
    inner = cv2.erode(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    assert tuple(np.median(img[inner], axis=0)) == ink_of("red")


@pytest.mark.parametrize("colour", ["black", "red", "green", "blue"])
def test_ink_colour_is_the_configured_ink(colour: str, tmp_path: Path) -> None:
    (path,) = render_sheets(PatternKind.PATH, colour, GEOMETRY, "A3", tmp_path / "p.pdf")
    discs = [
        d
        for d in pymupdf.open(path)[0].get_drawings()
        if d.get("fill") is not None and d["rect"].width * MM_PER_PT > 20
    ]
    assert len(discs) == 2
    assert {tuple(round(f * 255) for f in d["fill"]) for d in discs} == {ink_of(colour)}


def test_custom_colour_from_the_config_prints(tmp_path: Path) -> None:
    geometry = load_config(overrides={"patterns.colours.yellow.ink_rgb": [230, 200, 30]}).patterns
    (path,) = render_sheets(PatternKind.HOME, "yellow", geometry, "A3", tmp_path / "y.pdf")
    doc = pymupdf.open(path)
    assert doc.page_count == 2
    assert all(
        any(is_ink(d.get("fill"), (230, 200, 30)) for d in page.get_drawings()) for page in doc
    )


def test_unknown_colour_paper_and_format_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"'pink'.*allowed: black, red, green, blue"):
        render_sheets(PatternKind.PATH, "pink", GEOMETRY, "A3", tmp_path / "x.pdf")
    with pytest.raises(ValueError, match=r"'B5'.*allowed: A4, A3, A2, letter, tabloid"):
        render_sheets(PatternKind.PATH, "red", GEOMETRY, "B5", tmp_path / "x.pdf")
    with pytest.raises(ValueError, match="allowed: pdf, svg"):
        render_sheets(PatternKind.PATH, "red", GEOMETRY, "A3", tmp_path / "x.png", fmt="png")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="overlap_m"):
        plan_sheets(PatternKind.PATH, GEOMETRY, "A3", overlap_m=0.0)
    assert not list(tmp_path.iterdir())
    assert parse_paper("a3") is Paper.A3
    assert parse_paper(" Letter ") is Paper.LETTER


def _marks_on_page(page: Any) -> list[tuple[float, float]]:
    """Centres (page mm) of the alignment marks' small stroked circles (Ø 6 mm)."""
    return [
        to_page_mm(page, (d["rect"].x0 + d["rect"].x1) / 2, (d["rect"].y0 + d["rect"].y1) / 2)
        for d in page.get_drawings()
        if d.get("fill") is None
        and d["items"][0][0] == "c"
        and d["rect"].width * MM_PER_PT == pytest.approx(6.0, abs=0.1)
    ]


@pytest.mark.parametrize(
    ("kind", "colour", "paper"),
    [("home", "green", "A3"), ("destination", "blue", "A3"), ("path", "black", "A4")],
)
def test_alignment_marks_sit_at_the_same_floor_points_on_both_sheets(
    pdfs: dict[tuple[str, str, str], Path],
    kind: str,
    colour: str,
    paper: str,
) -> None:
    plan = plan_sheets(PatternKind(kind), GEOMETRY, paper)
    doc = pymupdf.open(pdfs[(kind, colour, paper)])
    assert doc.page_count == plan.n_sheets
    floor = {
        i: {tuple(round(v, 5) for v in to_floor_m(plan, i, *m)) for m in _marks_on_page(doc[i - 1])}
        for i in range(1, plan.n_sheets + 1)
    }
    for j in plan.joints:
        expected = {tuple(round(v, 5) for v in m) for m in j.marks}
        assert len(expected) >= 2
        for i in (j.first, j.second):  # measured on each sheet of the joint, to 0.01 mm
            assert all(any(math.dist(e, f) < 1e-5 for f in floor[i]) for e in expected)
        ink = [(c.x_m, c.y_m, c.radius_m) for c in plan.circles]
        assert all(math.dist(m, (x, y)) > r + 0.006 for m in j.marks for x, y, r in ink)


@pytest.mark.parametrize(
    ("kind", "colour", "paper"),
    [("home", "green", "A3"), ("destination", "blue", "A3"), ("path", "black", "A4")],
)
def test_the_pieces_over_all_sheets_rebuild_every_circle(
    pdfs: dict[tuple[str, str, str], Path],
    kind: str,
    colour: str,
    paper: str,
) -> None:
    """Rasterise each sheet, lay it on a floor canvas by its window, measure the union."""
    px_per_mm, dpi = 5, 127
    plan = plan_sheets(PatternKind(kind), GEOMETRY, paper)
    doc = pymupdf.open(pdfs[(kind, colour, paper)])
    x0 = min(s.window.x0_m for s in plan.sheets)
    y1 = max(s.window.y1_m for s in plan.sheets)
    w = round((max(s.window.x1_m for s in plan.sheets) - x0) * 1000 * px_per_mm)
    h = round((y1 - min(s.window.y0_m for s in plan.sheets)) * 1000 * px_per_mm)
    canvas, seen = np.zeros((h, w), bool), np.zeros((h, w), bool)
    margin_px = round(plan.margin_m * 1000 * px_per_mm)
    for s in plan.sheets:
        mask = ink_mask(doc[s.index - 1].get_pixmap(dpi=dpi), ink_of(colour))
        inner = np.zeros_like(mask)
        inner[margin_px:-margin_px, margin_px:-margin_px] = True
        assert not (mask & ~inner).any()  # ink stays inside the printable window
        win = mask[margin_px:-margin_px, margin_px:-margin_px]
        col_f = (s.window.x0_m - x0) * 1000 * px_per_mm
        row_f = (y1 - s.window.y1_m) * 1000 * px_per_mm
        col, row = round(col_f), round(row_f)
        assert abs(col - col_f) < 1e-6
        assert abs(row - row_f) < 1e-6
        sub = canvas[row : row + win.shape[0], col : col + win.shape[1]]
        both = seen[row : row + win.shape[0], col : col + win.shape[1]]
        if both.any():  # where two sheets overlap, their ink agrees (bar antialiased edges)
            assert (sub ^ win)[both].mean() < 0.002
        sub |= win
        both[:] = True
    n, _, stats, centroids = cv2.connectedComponentsWithStats(canvas.astype(np.uint8), 8)
    assert n - 1 == len(plan.circles)
    found = sorted((centroids[k][0], stats[k, cv2.CC_STAT_AREA]) for k in range(1, n))
    for c, (cx_px, area) in zip(sorted(plan.circles, key=lambda c: c.x_m), found, strict=True):
        assert 2 * math.sqrt(area / math.pi) / px_per_mm == pytest.approx(
            c.diameter_m * 1000, abs=0.5
        )
        assert x0 * 1000 + cx_px / px_per_mm == pytest.approx(c.x_m * 1000, abs=0.5)


def test_placements_agree_across_sheets() -> None:
    plan = plan_sheets(PatternKind.DESTINATION, GEOMETRY, "A3")
    placements = circle_placements(plan)
    by_circle: dict[int, list[Any]] = {}
    for sheet_places in placements:
        for p in sheet_places:
            by_circle.setdefault(p.circle, []).append(p)
    assert sorted(by_circle) == [0, 1, 2]
    whole = {i for i, ps in by_circle.items() if any(p.whole for p in ps)}
    assert whole == {0, 2}  # the large circles are whole; the small middle one is cut
    a, b = by_circle[1]
    shift_mm = (plan.sheets[1].window.x0_m - plan.sheets[0].window.x0_m) * 1000
    assert a.centre_mm[0] - b.centre_mm[0] == pytest.approx(shift_mm)
    assert a.diameter_mm == b.diameter_mm == pytest.approx(100.0)


def test_grey_marks_and_labels_are_thin_grey_and_clear_of_ink(
    pdfs: dict[tuple[str, str, str], Path],
) -> None:
    for (kind, colour, paper), path in pdfs.items():
        plan = plan_sheets(PatternKind(kind), GEOMETRY, paper)
        placed = circle_placements(plan)
        for page, sheet_places in zip(pymupdf.open(path), placed, strict=True):
            for d in page.get_drawings():
                if is_ink(d.get("fill"), ink_of(colour)):
                    continue
                for rgb in (d.get("color"), d.get("fill")):
                    if rgb is not None:  # neutral mid grey: no hue, far from black and ink
                        assert max(rgb) - min(rgb) < 0.01
                        assert 0.3 < rgb[0] < 0.85
                assert (d.get("width") or 0) <= 0.5
            texts = []
            for block in page.get_text("dict")["blocks"]:
                for line in block.get("lines", []):
                    for span in line["spans"]:
                        r, g, b = (
                            (span["color"] >> 16) & 255,
                            (span["color"] >> 8) & 255,
                            span["color"] & 255,
                        )
                        assert r == g == b
                        assert 80 < r < 220
                        assert span["size"] <= 7.5
                        texts.append(span["text"])
                        (u0, v1), (u1, v0) = (
                            to_page_mm(page, *span["bbox"][:2]),
                            to_page_mm(page, *span["bbox"][2:]),
                        )
                        for p in sheet_places:  # no text box touches a disc
                            cu, cv = p.centre_mm
                            du = cu - min(max(cu, u0), u1)
                            dv = cv - min(max(cv, v0), v1)
                            assert math.hypot(du, dv) > p.diameter_mm / 2 + 1.0
            joined = " ".join(texts)
            i = page.number + 1
            assert f"sheet {i} of {plan.n_sheets}" in joined
            assert "100 mm — check with a ruler" in joined
            assert "print at 100 % / actual size, no fit-to-page" in joined.lower()
            assert ("outbound" if kind == "path" else "pattern axis") in joined
            assert kind.upper() in joined
            assert colour in joined
            if plan.n_sheets > 1:
                assert "trim" in joined
                assert "overlap" in joined
                assert "Joins:" in joined


def test_scale_bar_is_100_mm_with_10_mm_ticks(pdfs: dict[tuple[str, str, str], Path]) -> None:
    page = pymupdf.open(pdfs[("path", "red", "A3")])[0]
    lines = [
        d["rect"]
        for d in page.get_drawings()
        if d.get("fill") is None and len(d["items"]) == 1 and d["items"][0][0] == "l"
    ]
    bar = max((r for r in lines if r.height == 0), key=lambda r: r.width)
    assert bar.width * MM_PER_PT == pytest.approx(100.0, abs=0.05)
    ticks = sorted(
        r.x0
        for r in lines
        if r.width == 0 and r.y1 == pytest.approx(bar.y1) and bar.x0 - 0.01 <= r.x0 <= bar.x1 + 0.01
    )
    assert len(ticks) == 11
    assert np.diff(ticks) * MM_PER_PT == pytest.approx([10.0] * 10, abs=0.01)


def test_svg_sheets_parse_and_say_their_size_in_mm(tmp_path: Path) -> None:
    paths = render_sheets(PatternKind.HOME, "red", GEOMETRY, "A3", tmp_path / "home.svg", fmt="svg")
    assert [p.name for p in paths] == ["home-1.svg", "home-2.svg"]
    for p in paths:
        root = ET.parse(p).getroot()
        assert (root.get("width"), root.get("height")) == ("420mm", "297mm")
        vb = [float(v) for v in (root.get("viewBox") or "").split()]
        assert vb[2] * MM_PER_PT == pytest.approx(420.0, abs=0.01)
        assert vb[3] * MM_PER_PT == pytest.approx(297.0, abs=0.01)
        assert "#cd2328" in p.read_text(encoding="utf-8")  # ink (205, 35, 40)
    (single,) = render_sheets(
        PatternKind.PATH, "red", GEOMETRY, "A3", tmp_path / "path.svg", fmt="svg"
    )
    assert single == tmp_path / "path.svg"
    assert single.exists()
