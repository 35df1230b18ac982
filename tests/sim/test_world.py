"""Site and route generation: seeded, saved exactly, and every placement invariant holds."""

from __future__ import annotations

import math
import time
from itertools import combinations
from typing import Any

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import Config, load_config
from floorpilot.geometry.coverage import camera_info
from floorpilot.patterns.layout import PatternKind
from floorpilot.patterns.placement import tangent_headings_rad
from floorpilot.sim.mapplot import plot_site
from floorpilot.sim.site import (
    HARSH_FLOORS,
    Clutter,
    ClutterKind,
    FloorKind,
    Site,
    load_site,
    save_site,
)
from floorpilot.sim.world import (
    DISTRACTOR_RGB,
    SiteGenerationError,
    cable_centreline_m,
    clutter_distance_m,
    generate_site,
    generate_site_seeded,
    route_colours,
    wrong_disc_diameters_m,
)

MARGIN_M, CLEARANCE_M, EPS = 0.5, 0.05, 1e-9


def cfg(**simulator: Any) -> Config:
    return load_config(overrides={f"simulator.{k}": v for k, v in simulator.items()})


def site_for(seed: int, **simulator: Any) -> tuple[Site, Config]:
    config = cfg(**simulator)
    return generate_site(config, np.random.default_rng(seed)), config


def all_circles(site: Site) -> tuple[np.ndarray, np.ndarray]:
    circles = [c for r in site.routes for p in r.patterns for c in p.circles]
    return np.array([c.centre_m for c in circles]), np.array([c.radius_m for c in circles])


def check_invariants(site: Site, config: Config) -> None:
    legs = camera_info(config).legs
    sim = config.simulator
    assert site.size_m == tuple(sim.site_size_m)
    xy, r = all_circles(site)
    # every circle inside the site, with the margin
    assert np.all(xy - r[:, None] >= MARGIN_M - EPS)
    assert np.all(xy + r[:, None] <= np.array(site.size_m) - MARGIN_M + EPS)
    # no two circles of any patterns come closer than the rim clearance
    gap = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) - r[:, None] - r[None]
    np.fill_diagonal(gap, np.inf)
    assert gap.min() >= CLEARANCE_M - EPS
    assert len({route.colour for route in site.routes}) == len(site.routes) == sim.routes
    for route in site.routes:
        kinds = [p.kind for p in route.patterns]
        n = sim.n_path_patterns
        assert kinds == [PatternKind.HOME] + [PatternKind.PATH] * n + [PatternKind.DESTINATION]
        assert all(p.colour == route.colour for p in route.patterns)
        refs = np.array([p.reference.centre_m for p in route.patterns])
        legs_xy = np.diff(refs, axis=0)
        lengths = np.hypot(legs_xy[:, 0], legs_xy[:, 1])
        assert np.all(lengths >= legs.min_m - EPS)
        assert np.all(lengths <= legs.max_m + EPS)
        headings = np.arctan2(legs_xy[:, 1], legs_xy[:, 0])
        turns = np.angle(np.exp(1j * np.diff(headings)))
        assert np.all(np.abs(turns) <= math.radians(sim.max_turn_deg) + EPS)
        for i, j in combinations(range(len(refs)), 2):
            if j > i + 1:  # no loop back near an earlier pattern of the same route
                assert np.hypot(*(refs[j] - refs[i])) >= legs.min_m - EPS
        tangents = tangent_headings_rad(refs)
        for i, p in enumerate(route.patterns):
            assert math.isclose(p.pose.heading_rad, tangents[i], abs_tol=1e-9)
            if p.kind is PatternKind.PATH:
                small, large = p.circles
                arrow = np.array(large.centre_m) - np.array(small.centre_m)
                assert np.dot(arrow, legs_xy[i - 1]) > 0
                assert np.dot(arrow, legs_xy[i]) > 0
    check_clutter(site)


def check_clutter(site: Site) -> None:
    xy, r = all_circles(site)
    g = site.geometry
    for c in site.clutter:
        assert np.all(clutter_distance_m(c, xy) - r >= CLEARANCE_M - EPS), c
        if c.kind is ClutterKind.DISC:
            for d in (g.large_diameter_m, g.small_diameter_m):
                assert abs(c.size_m[0] - d) / d > 0.15, c
            assert 0.03 <= c.size_m[0] <= 0.4
        # all of it on the floor: its far points lie inside the site
        extent = c.size_m[0] / 2 if c.kind is ClutterKind.DISC else sum(c.size_m) / 2
        assert extent <= c.x_m <= site.size_m[0] - extent
        assert extent <= c.y_m <= site.size_m[1] - extent


# --------------------------------------------------------------------------------------------
# Seeds and files


def test_same_seed_same_site_and_different_seeds_differ():
    a, _ = site_for(7, routes=3, floor="harsh")
    b, _ = site_for(7, routes=3, floor="harsh")
    c, _ = site_for(8, routes=3, floor="harsh")
    assert a.to_dict() == b.to_dict()
    assert a == b
    assert a.to_dict() != c.to_dict()


def test_seeded_convenience_uses_the_config_seed():
    config = cfg(seed=11)
    assert generate_site_seeded(config) == generate_site(config, np.random.default_rng(11))
    assert generate_site_seeded(config) != generate_site_seeded(cfg(seed=12))


def test_yaml_round_trip_is_exact(tmp_path):
    site, _ = site_for(3, routes=3, floor="harsh")
    path = tmp_path / "site.yaml"
    save_site(site, path)
    loaded = load_site(path)
    assert loaded.to_dict() == site.to_dict()
    assert loaded == site  # headings survive the file's degrees bit for bit


# --------------------------------------------------------------------------------------------
# Sites and routes


def test_default_site_is_one_black_route_on_a_clean_floor():
    site, config = site_for(0)
    assert site.floor is FloorKind.CLEAN
    assert [r.colour for r in site.routes] == ["black"]
    assert len(site.routes[0].patterns) == 12
    assert site.clutter == ()
    check_invariants(site, config)


def test_three_route_harsh_site():
    site, config = site_for(5, routes=3, floor="harsh")
    assert site.floor in HARSH_FLOORS
    assert [r.colour for r in site.routes] == ["red", "green", "blue"]
    assert {c.kind for c in site.clutter} == set(ClutterKind)
    check_invariants(site, config)
    inks = np.array([config.patterns.colours[r.colour].ink_rgb for r in site.routes])
    others = np.array(list(DISTRACTOR_RGB.values()))
    rgb = np.array([c.rgb for c in site.clutter])
    near_ink = np.min(np.abs(rgb[:, None, :] - inks[None]).max(axis=2), axis=1) <= 50
    near_other = np.min(np.abs(rgb[:, None, :] - others[None]).max(axis=2), axis=1) <= 50
    assert near_ink.any()
    assert near_other.any()
    assert np.all(near_ink | near_other)


def test_clutter_sizes_per_kind():
    site, _ = site_for(9, routes=2, floor="harsh", clutter_per_m2=1.0)
    ranges = {
        ClutterKind.TAPE: ((0.3, 1.5), (0.03, 0.05)),
        ClutterKind.DISC: ((0.03, 0.4), (0.03, 0.4)),
        ClutterKind.BOX: ((0.3, 0.6), (0.3, 0.6)),
        ClutterKind.CABLE: ((0.5, 2.0), (0.01, 0.01)),
        ClutterKind.STAIN: ((0.1, 0.5), (0.05, 0.5)),
        ClutterKind.LOGO: ((0.1, 0.3), (0.05, 0.3)),
    }
    for c in site.clutter:
        (l_lo, l_hi), (w_lo, w_hi) = ranges[c.kind]
        assert l_lo <= c.size_m[0] <= l_hi
        assert w_lo - EPS <= c.size_m[1] <= w_hi + EPS
        if c.kind is not ClutterKind.CABLE:
            assert c.curl == 0.0
    assert len(site.clutter) > 100
    check_clutter(site)


def test_floor_choices():
    assert site_for(1, floor="wood")[0].floor is FloorKind.WOOD
    assert site_for(1, floor="checker")[0].floor is FloorKind.CHECKER
    config = cfg(floor="harsh", n_path_patterns=1, clutter_per_m2=0.0)
    floors = {generate_site(config, np.random.default_rng(s)).floor for s in range(40)}
    assert floors == set(HARSH_FLOORS)


def test_route_colours():
    assert route_colours(cfg(), FloorKind.CLEAN) == ("black",)
    assert route_colours(cfg(), FloorKind.WOOD) == ("red",)
    assert route_colours(cfg(routes=2), FloorKind.CLEAN) == ("red", "green")
    assert route_colours(cfg(routes=4), FloorKind.CLEAN) == ("red", "green", "blue", "black")
    extra = load_config(
        overrides={"simulator.routes": 5, "patterns.colours.cyan": {"ink_rgb": [0, 160, 200]}}
    )
    assert route_colours(extra, FloorKind.CLEAN)[3:] == ("black", "cyan")


def test_short_and_straight_routes():
    site, config = site_for(2, n_path_patterns=0)
    assert [p.kind for p in site.routes[0].patterns] == [PatternKind.HOME, PatternKind.DESTINATION]
    check_invariants(site, config)
    site, config = site_for(2, n_path_patterns=2, max_turn_deg=0)
    check_invariants(site, config)
    headings = {round(p.pose.heading_rad, 9) for p in site.routes[0].patterns}
    assert len(headings) == 1


def test_too_many_routes_is_a_clear_error():
    with pytest.raises(SiteGenerationError, match=r"simulator\.routes: 5 routes need 5 colours"):
        site_for(0, routes=5)


@pytest.mark.parametrize("size_m", [[2.0, 2.0], [4.0, 4.0]])
def test_impossible_site_fails_fast(size_m):
    start = time.perf_counter()
    with pytest.raises(SiteGenerationError, match=r"cannot place route 'black'") as err:
        site_for(0, site_size_m=size_m, n_path_patterns=10)
    assert time.perf_counter() - start < 5.0
    assert "\n" not in str(err.value)


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    routes=st.integers(1, 3),
    floor=st.sampled_from(["clean", "harsh"]),
    max_turn_deg=st.sampled_from([30.0, 60.0, 150.0]),
)
def test_invariants_hold_for_any_seed(seed, routes, floor, max_turn_deg):
    site, config = site_for(seed, routes=routes, floor=floor, max_turn_deg=max_turn_deg)
    check_invariants(site, config)
    if site.floor is FloorKind.CLEAN:
        assert site.clutter == ()


# --------------------------------------------------------------------------------------------
# Clutter geometry


def test_wrong_disc_diameters_leave_out_the_pattern_sizes():
    intervals = np.array(wrong_disc_diameters_m(cfg().patterns))
    assert intervals == pytest.approx(np.array([[0.03, 0.085], [0.115, 0.17], [0.23, 0.4]]))
    odd = load_config(overrides={"patterns.large_diameter_m": 0.36, "patterns.spacing_m": 0.4})
    assert np.array(wrong_disc_diameters_m(odd.patterns)) == pytest.approx(
        np.array([[0.03, 0.085], [0.115, 0.306]])
    )


def make(kind: ClutterKind, size_m: tuple[float, float], curl: float = 0.0) -> Clutter:
    return Clutter(kind, 1.0, 2.0, math.pi / 2, size_m, (0, 0, 0), curl)


def test_clutter_distance():
    box = make(ClutterKind.BOX, (0.4, 0.2))  # along y after the 90° heading
    d = clutter_distance_m(box, [(1.0, 2.0), (1.0, 2.5), (1.3, 2.0), (1.4, 2.5)])
    assert d == pytest.approx([0.0, 0.3, 0.2, math.hypot(0.3, 0.3)])
    disc = make(ClutterKind.DISC, (0.2, 0.2))
    assert clutter_distance_m(disc, [(1.5, 2.0)]) == pytest.approx([0.4])
    cable = make(ClutterKind.CABLE, (1.0, 0.02))
    assert clutter_distance_m(cable, [(1.5, 2.0), (1.0, 2.7)]) == pytest.approx([0.49, 0.19])


def test_cable_is_an_arc_of_its_length_turning_by_its_curl():
    cable = make(ClutterKind.CABLE, (1.5, 0.01), curl=2.0)
    line = cable_centreline_m(cable, n=201)
    assert np.sum(np.hypot(*np.diff(line, axis=0).T)) == pytest.approx(1.5, rel=1e-4)
    assert line[100] == pytest.approx((1.0, 2.0))
    ends = np.diff(line[[0, 1, -2, -1]], axis=0)[[0, 2]]
    turn = np.angle(np.exp(1j * np.diff(np.arctan2(ends[:, 1], ends[:, 0]))))
    assert turn == pytest.approx([2.0], abs=0.02)
    mid = line[101] - line[99]
    assert math.atan2(mid[1], mid[0]) == pytest.approx(math.pi / 2, abs=1e-3)


# --------------------------------------------------------------------------------------------
# Map plot


def test_map_png_decodes_with_the_expected_size(tmp_path):
    site, _ = site_for(4, routes=3, floor="harsh")
    out = plot_site(site, tmp_path / "map.png")
    image = cv2.imread(str(out))
    assert image is not None
    assert image.shape == (900, 1100, 3)
    small = cv2.imread(str(plot_site(site, tmp_path / "small.png", size_px=(640, 480), dpi=80)))
    assert small.shape == (480, 640, 3)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # something was drawn
