"""The paper's Step 3 in pixel space: pairs, triples and the choice between them."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import load_config
from floorpilot.geometry.measures import Travel
from floorpilot.patterns.layout import PatternKind
from floorpilot.vision import group
from floorpilot.vision.group import Grouping, Ring, group_paper
from floorpilot.vision.result import Blob, GroupRejection, RejectedGroup

DET = load_config().detector
SIZE = (640, 480)


def _rings(spec: list[tuple[float, float, float]]) -> list[Ring]:
    return [
        Ring(
            Blob("black", 50.0, (u, v), (0, 0, 1, 1), (major, major / 3), 0.0, False),
            (0, 0),
            0,
            None,
            1,
        )
        for u, v, major in spec
    ]


def _published(rings: list[Ring]) -> tuple[list[Grouping], list[RejectedGroup]]:
    """Step 3 written out as the paper reads: every pair, every two pairs that share a
    circle, all ranked (`group._select`)."""
    w, h = SIZE
    dp_max, ld_max = h / DET.n_max_pairs, w / DET.n_max_pairs
    pairs, rejected = [], []
    for a, b in itertools.combinations(rings, 2):
        (ua, va), (ub, vb) = a.blob.centroid_px, b.blob.centroid_px
        if abs(va - vb) >= dp_max or abs(ua - ub) >= ld_max:
            continue
        s, lg = (a, b) if a.blob.axes_px[0] < b.blob.axes_px[0] else (b, a)
        if lg.blob.axes_px[0] - s.blob.axes_px[0] < DET.r_ratio * lg.blob.axes_px[0]:
            centroids = (s.blob.centroid_px, lg.blob.centroid_px)
            rejected.append(RejectedGroup("black", centroids, GroupRejection.SIZES))
            continue
        pairs.append((s, lg))
    cands = []
    for p, q in itertools.combinations(pairs, 2):
        if p[0] is q[0] or p[1] is q[1]:
            mid, ends = (p[0], (p[1], q[1])) if p[0] is q[0] else (p[1], (p[0], q[0]))
            kind = PatternKind.DESTINATION if p[0] is q[0] else PatternKind.HOME
            top, bottom = sorted(ends, key=lambda r: -r.blob.centroid_px[1])
            cands.append((3, 1.0, Grouping(kind, "black", (top, mid, bottom), None, 1.0)))
    for s, lg in pairs:
        way = Travel.OUTBOUND if lg.blob.centroid_px[1] < s.blob.centroid_px[1] else Travel.INBOUND
        cands.append((2, 1.0, Grouping(PatternKind.PATH, "black", (s, lg), way, 1.0)))
    return group._select(cands, rejected)


def _first_conflicts(rejected: list[RejectedGroup], n: int) -> list[RejectedGroup]:
    out, conflicts = [], 0
    for r in rejected:
        if r.reason is GroupRejection.CONFLICT:
            conflicts += 1
            if conflicts > n:
                continue
        out.append(r)
    return out


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(0, 200), st.floats(0, 120), st.floats(4, 60)),
        min_size=0,
        max_size=14,
    )
)
def test_paper_grouping_chooses_as_the_published_ranking_does(spec):
    rings = _rings(spec)
    chosen, rejected = group_paper(rings, DET, SIZE)
    want, want_rejected = _published(rings)
    assert [(g.kind, g.rings, g.direction) for g in chosen] == [
        (g.kind, g.rings, g.direction) for g in want
    ]
    assert rejected == _first_conflicts(want_rejected, group._MAX_CONFLICTS)


def test_a_dense_noise_field_is_grouped_with_a_bounded_report():
    """80 rings of two sizes within each other's reach: the published ranking passes over
    51,929 groupings for a shared circle; the same 20 are chosen, and only the first
    conflicts are reported."""
    rings = _rings([(3.0 * k, 2.0 * (k % 7), 10.0 if k % 2 else 30.0) for k in range(80)])
    chosen, rejected = group_paper(rings, DET, SIZE)
    want, want_rejected = _published(rings)
    assert len(want) == 20
    assert [(g.kind, g.rings) for g in chosen] == [(g.kind, g.rings) for g in want]
    conflicts = [r for r in rejected if r.reason is GroupRejection.CONFLICT]
    assert len(conflicts) == group._MAX_CONFLICTS
    assert sum(r.reason is GroupRejection.CONFLICT for r in want_rejected) == 51929
    used = [id(r) for g in chosen for r in g.rings]
    assert len(used) == len(set(used))  # no circle in two groupings
