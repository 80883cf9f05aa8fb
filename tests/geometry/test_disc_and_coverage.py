"""Visibility discs C = VP ∩ B (Def. 2) and the coverage objective H (eq. 2) against independent references.

References (``oracle.py``): the brute-force visibility polygon, the closed-form circle–polygon
intersection area, inscribed/circumscribed 1024-gon brackets of the discs (unions by shapely), and
Green's-theorem Gaussian integrals over those brackets; plus a Monte-Carlo estimate for the density.
"""

from __future__ import annotations

import functools
import math
import pathlib

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.geometry.union import Density, coverage, exposed_boundary, gaussian_mixture, max_coverage, pack
from sim.geometry.visibility import visibility, visibility_disc
from tests.support import oracle
from tests.support.catalogue import environment, point_cases, points
from tests.support.strategies import environment_and_point, environments, points_in


@functools.cache
def _ref_vp(env_name, p):
    return oracle.visibility_polygon(environment(env_name), p)[0]


# -- visibility discs ---------------------------------------------------------------------------------------

RADIUS_FRACTIONS = (0.04, 0.15, 0.5)


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_disc_area_matches_closed_form(case, name):
    env, p = case.env, case.points[name]
    vis = visibility(env, p)
    ref = _ref_vp(case.name, p)
    for frac in RADIUS_FRACTIONS:
        r = frac * env.diameter
        disc = visibility_disc(env, p, r)
        want = oracle.circle_polygon_area(ref, p, r)
        # both are exact formulas evaluated in double precision over O(m) pieces: 1e-9 relative leaves
        # a margin of 10^5 over the rounding; abs term: a point in a sharp corner has a tiny C
        assert disc.area == pytest.approx(want, rel=1e-9, abs=1e-12 * r * r), (r, disc.area, want)
        assert disc.area == pytest.approx(
            oracle.circle_polygon_area(vis.polygon, p, r), rel=1e-9, abs=1e-12 * r * r
        )
        assert disc.area <= math.pi * r * r * (1 + 1e-12)
        assert disc.radius == r
        np.testing.assert_array_equal(disc.center, np.asarray(p, float))


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_infinite_radius_gives_the_visibility_polygon(case, name):
    env, p = case.env, case.points[name]
    disc = visibility_disc(env, p, math.inf)
    assert disc.area == pytest.approx(_ref_vp(case.name, p).area, rel=1e-9)
    assert len(disc.arcs) == 0
    assert disc.radius == math.inf


def _in_arcs(theta, arcs):
    if len(arcs) == 0:
        return np.zeros_like(theta, dtype=bool)
    t0, t1 = arcs[:, 0], arcs[:, 1]
    rel = (theta[:, None] - t0[None, :]) % (2 * math.pi)
    return (rel <= (t1 - t0)[None, :]).any(axis=1)


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_disc_arcs_are_where_the_circle_is_visible(case, name):
    """An angle is in ``.arcs`` exactly when VP reaches beyond the circle in that direction."""
    env, p = case.env, case.points[name]
    r = 0.15 * env.diameter
    disc = visibility_disc(env, p, r)
    arcs = np.asarray(disc.arcs, float).reshape(-1, 2)
    if len(arcs):
        assert (arcs[:, 1] > arcs[:, 0]).all()
        assert (arcs[:, 0] > -math.pi - 1e-12).all() and (arcs[:, 0] <= math.pi).all()
        assert (arcs[:, 1] - arcs[:, 0] <= 2 * math.pi + 1e-12).all()
    th = np.random.default_rng(1).uniform(-math.pi, math.pi, 720)
    reach = oracle.first_hits(env, p, thetas=th)[0]
    inside = _in_arcs(th, arcs)
    # 1e-9 relative margin: the radial distance is known to ~1e-15, the arc ends to ~1e-15 rad
    assert inside[reach > r * (1 + 1e-9)].all()
    assert not inside[reach < r * (1 - 1e-9)].any()
    assert disc.arc_length() == pytest.approx(
        r * float((arcs[:, 1] - arcs[:, 0]).sum()) if len(arcs) else 0.0
    )


TANGENT = [
    # (environment, centre, radius, why): the circle touches ∂A without crossing it
    ("square", (1.5, 1.0), 0.5, "touches the right wall at θ = 0"),
    ("square", (0.5, 1.0), 0.5, "touches the left wall at θ = π"),
    ("square", (1.0, 1.5), 0.5, "touches the top wall at θ = π/2"),
    ("square", (1.0, 1.0), 1.0, "touches all four walls"),
    ("one_hole", (3.0, 1.5), 1.0, "touches the hole's right edge (θ = π) and the outer wall (θ = 0)"),
    ("one_hole", (0.5, 1.375), 0.5, "touches the hole's left edge at θ = 0 and the outer wall at θ = π"),
    ("one_hole", (1.5, 2.375), 0.625, "touches the hole's top edge (θ = −π/2) and the ceiling (θ = π/2)"),
]


@pytest.mark.parametrize(("env_name", "p", "r", "why"), TANGENT, ids=[t[3] for t in TANGENT])
def test_disc_tangent_to_the_boundary(env_name, p, r, why):
    """A circle that touches ∂A from inside keeps its whole disc: |C| = πr², one full arc."""
    env = environment(env_name)
    disc = visibility_disc(env, p, r)
    assert oracle.circle_polygon_area(_ref_vp(env_name, p), p, r) == pytest.approx(math.pi * r * r, rel=1e-12)
    assert disc.area == pytest.approx(math.pi * r * r, rel=1e-12), f"{env_name} centre {p} r={r}: {why}"
    assert len(disc.arcs) == 1 and disc.arcs[0, 1] - disc.arcs[0, 0] == pytest.approx(2 * math.pi)


@pytest.mark.parametrize(("case", "name"), point_cases(), ids=str)
def test_disc_through_and_near_vertices(case, name):
    """Circles through VP vertices (exactly, or 1e-12 relative either side): |C| still matches.

    |C| is continuous in r (d|C|/dr ≤ 2πr), so these radii are not special for the exact area; they are
    where an implementation pairs circle/boundary crossings that (nearly) coincide.
    """
    env, p = case.env, case.points[name]
    vis = visibility(env, p)
    ref = _ref_vp(case.name, p)
    d = np.linalg.norm(vis.vertices - np.asarray(p, float), axis=1)
    d = np.unique(d[d > 1e-9 * env.diameter])[:6]
    bad = []
    for r in np.concatenate([d, d * (1 + 1e-12), d * (1 - 1e-12)]):
        got = visibility_disc(env, p, float(r)).area
        want = oracle.circle_polygon_area(ref, p, float(r))
        if abs(got - want) > 1e-9 * want + 1e-12 * r * r:
            bad.append((float(r), got, want))
    assert not bad, f"{case.name} {p}: (radius, area, exact) {bad[:4]} ({len(bad)} of {3 * len(d)})"


DRAW_CASES = [
    ("L", "graze"),
    ("comb", "interior"),
    ("holes", "interior_between"),
    ("collinear", "graze_edge"),
    ("one_hole", "hole_corner"),
    ("star", "interior_off"),
]


@pytest.mark.parametrize(("env_name", "pname"), DRAW_CASES)
@pytest.mark.parametrize("err_frac", [1e-2, 1e-4])
def test_to_polygon_is_within_max_error(env_name, pname, err_frac):
    """Hausdorff(to_polygon(e), C) ≤ e, checked as P ⊆ C ⊕ e and C ⊆ P ⊕ e.

    C is bracketed by the oracle VP clipped to inscribed / circumscribed 4096-gons (C_in ⊆ C ⊆ C_out,
    each within δ = r(1/cos(π/4096) − 1) ≈ 3e-7·r of C).  shapely buffers are inscribed in the true
    offsets, with chord error e(1 − cos(π/256)) < 1e-4·e at 64 segments per quarter, so the checks
    use e·(1 + 1e-4) + 2δ: sound, and tight enough that e/2 would fail for a wrong polygon.
    """
    env = environment(env_name)
    p = points(env_name)[pname]
    r = 0.3 * env.diameter
    e = err_frac * r
    poly = visibility_disc(env, p, r).to_polygon(e)
    vp = _ref_vp(env_name, p)
    inner, outer = oracle.disc_polygons(p, r, 4096)
    c_in, c_out = vp.intersection(inner), vp.intersection(outer)
    delta = r * (1 / math.cos(math.pi / 4096) - 1)
    slack = e * (1 + 1e-4) + 2 * delta + 1e-12 * env.diameter
    assert poly.is_valid and not poly.is_empty
    assert c_out.buffer(slack, quad_segs=64).covers(poly)
    assert poly.buffer(slack, quad_segs=64).covers(c_in)
    exact = oracle.circle_polygon_area(vp, p, r)
    assert abs(poly.area - exact) <= poly.length * e


# -- coverage H (eq. 2) -------------------------------------------------------------------------------------

PAPER_RADII = [0.18, 0.42, 0.47, 0.48, 0.5, 0.55, 0.58, 0.62, 0.67, 0.74]  # study 3 of Section 4


def _random_interior(env, n, seed):
    rng = np.random.default_rng(seed)
    tris = [
        np.asarray(t.exterior.coords)[:3] for t in shapely.constrained_delaunay_triangles(env.polygon).geoms
    ]
    area = np.array([shapely.Polygon(t).area for t in tris])
    out = []
    for k in rng.choice(len(tris), size=n, p=area / area.sum()):
        w = rng.uniform(0.05, 1.0, 3)
        out.append(tuple(((w / w.sum()) @ tris[k]).tolist()))
    return out


SCENARIOS = {
    "square_one": ("square", [(1.0, 1.0)], [0.5]),
    "square_corner": ("square", [(0.0, 0.0)], [1.0]),
    "square_two": ("square", [(0.5, 1.0), (1.5, 1.0)], [0.6, 0.6]),
    "square_coincident": ("square", [(1.0, 1.0), (1.0, 1.0)], [0.5, 0.5]),
    "square_nested": ("square", [(1.0, 1.0), (1.125, 1.0)], [0.75, 0.25]),
    "L_two": ("L", [(0.25, 0.25), (0.25, 1.25)], [0.4, 0.7]),
    "comb_teeth": (
        "comb",
        [(0.25, 2.5), (1.375, 2.0), (2.5, 2.0), (3.625, 2.0), (4.75, 2.0), (2.5, 0.5)],
        [0.18, 0.42, 0.47, 0.48, 0.5, 1.0],
    ),
    "rooms": (
        "rooms",
        [(0.875, 0.875), (2.875, 0.875), (4.875, 0.875), (2.5, 3.0), (1.875, 0.875)],
        PAPER_RADII[5:],
    ),
    "one_hole_boundary": (
        "one_hole",
        [(3.0, 1.5), (0.5, 0.5), (1.5, 1.0), (1.0, 1.0)],
        [0.875, 1.5, 0.75, 0.6],  # not 1.0: that circle is tangent to two walls (own test above)
    ),
    "square_tangent_ext": ("square", [(0.75, 1.0), (1.25, 1.0)], [0.25, 0.25]),
    "square_tangent_wall": ("square", [(1.5, 1.0), (0.5, 1.0)], [0.5, 0.25]),  # circle 0 touches x = 2
    "zigzag_touching": ("zigzag", [(5.0, 1.5)], [math.sqrt(1.25)]),  # passes (4.5|5.5, 0.5|2.5)
    "square_tangent_int": ("square", [(1.0, 1.0), (1.25, 1.0)], [0.5, 0.25]),
    "holes_paper": ("holes", "random", PAPER_RADII),
    "collinear_mixed": (
        "collinear",
        [(0.0, 2.0), (0.5, 2.0), (3.0, 2.0), (3.0, 1.0)],
        [1.0, 2.0, 0.5, math.inf],
    ),
    "zigzag": ("zigzag", "random6", [2.0] * 6),
    "star": ("star", "random8", [0.5, 0.6, 0.7, 0.8, 0.5, 0.6, 0.7, 0.8]),
    "spiral_unlimited": ("spiral", [(0.25, 0.25), (2.0, 2.25), (4.75, 4.75)], [math.inf] * 3),
}


@functools.cache
def _scenario(key):
    env_name, pos, radii = SCENARIOS[key]
    env = environment(env_name)
    if isinstance(pos, str):
        n = len(radii)
        pos = _random_interior(env, n, seed=len(key))
    return env, [tuple(map(float, q)) for q in pos], [float(r) for r in radii]


@functools.cache
def _bracket(key, n=1024):
    """(U_in, U_out): unions of VP_i ∩ inscribed / circumscribed n-gons of B_i (so U_in ⊆ U ⊆ U_out)."""
    env, pos, radii = _scenario(key)
    inner, outer = [], []
    for q, r in zip(pos, radii, strict=True):
        vp = _ref_vp(env.name, q)
        if math.isinf(r):
            inner.append(vp)
            outer.append(vp)
            continue
        i_gon, o_gon = oracle.disc_polygons(q, r, n)
        inner.append(vp.intersection(i_gon))
        outer.append(vp.intersection(o_gon))
    return shapely.union_all(inner), shapely.union_all(outer)


@pytest.mark.parametrize("key", sorted(SCENARIOS))
def test_coverage_is_inside_the_polygon_bracket(key):
    env, pos, radii = _scenario(key)
    h = coverage(env, pos, radii)
    u_in, u_out = _bracket(key)
    lo, hi = u_in.area / env.area, u_out.area / env.area
    # the bracket is tight (the 1024-gons differ from the disc by < 1e-5 of its area), so this is a
    # real test; 1e-12 absorbs the rounding of shapely's overlay and of both area sums
    assert hi - lo < 2e-5 * max(hi, 1e-3)
    assert lo - 1e-12 <= h <= hi + 1e-12, (lo, h, hi)
    assert 0.0 <= h <= max_coverage(env, radii) + 1e-12


def test_coverage_hand_values():
    sq = environment("square")
    assert coverage(sq, [(1.0, 1.0)], [0.5]) == pytest.approx(math.pi * 0.25 / 4, rel=1e-14)
    assert coverage(sq, [(0.0, 0.0)], [1.0]) == pytest.approx(math.pi / 16, rel=1e-14)
    assert coverage(sq, [(1.0, 1.0), (1.0, 1.0)], [0.5, 0.5]) == pytest.approx(math.pi / 16, rel=1e-14)
    assert coverage(sq, [(1.0, 1.0)], [math.inf]) == pytest.approx(1.0, rel=1e-14)
    # two discs in the square, centres d apart: 2πr² − lens, lens = 2r²acos(d/2r) − (d/2)√(4r² − d²)
    r, d = 0.5, 0.5
    lens = 2 * r * r * math.acos(d / (2 * r)) - 0.5 * d * math.sqrt(4 * r * r - d * d)
    assert coverage(sq, [(0.75, 1.0), (1.25, 1.0)], [r, r]) == pytest.approx(
        (2 * math.pi * r * r - lens) / 4, rel=1e-13
    )


def test_unlimited_radii_cover_the_union_of_visibility_polygons():
    env, pos, radii = _scenario("spiral_unlimited")
    union = shapely.union_all([_ref_vp(env.name, q) for q in pos])
    assert coverage(env, pos, radii) == pytest.approx(union.area / env.area, rel=1e-9)


def test_crossing_shadows_in_a_pillar_hall_are_all_counted():
    """Two robots' pillar shadows cross in O(nm) places, so the union's boundary has more pieces
    than robot i's disc has edges: the kernel's output grows instead of dropping them."""
    env = environment("pillars")
    pos = [(0.5, 0.5), (4.5, 4.5), (7.5, 0.5)]
    radii = [math.inf] * 3
    packed = pack([visibility(env, q) for q in pos], radii)
    ex = exposed_boundary(packed, 0, [1, 2], scale=env.diameter)
    # more pieces than the first buffer holds (robot 0's edges + 8): the growth is exercised
    assert len(ex.segments) > packed.vstart[1] - packed.vstart[0] + 8
    union = shapely.union_all([_ref_vp("pillars", q) for q in pos])
    # both are exact; shapely's overlay rounds each of its ~1000 vertices once
    assert coverage(env, pos, radii) == pytest.approx(union.area / env.area, rel=1e-12)


def test_max_coverage_formula():
    sq = environment("square")
    assert max_coverage(sq, [0.2, 0.3]) == pytest.approx(math.pi * (0.04 + 0.09) / 4, rel=1e-15)
    assert max_coverage(sq, [0.5] * 4) == pytest.approx(math.pi / 4, rel=1e-15)
    assert max_coverage(sq, [2.0]) == 1.0
    assert max_coverage(sq, [0.1, math.inf]) == 1.0
    holes = environment("holes")
    want = min(math.pi * sum(r * r for r in PAPER_RADII) / holes.area, 1.0)
    assert max_coverage(holes, PAPER_RADII) == pytest.approx(want, rel=1e-15)


def test_coverage_names_a_robot_outside():
    env = environment("one_hole")
    with pytest.raises(ValueError, match=r"robot 1\b.*1\.5.*1\.25"):
        coverage(env, [(3.0, 1.5), (1.5, 1.25)], [1.0, 1.0])  # robot 1 is inside the hole


# -- densities ----------------------------------------------------------------------------------------------

MIXTURES = {
    "rooms": ([(0.875, 0.875), (2.5, 3.0), (5.0, 1.25)], [0.5, 0.3, 0.8], [1.0, 2.0, 0.5]),
    "holes_paper": ([(1.5, 2.5), (4.5, 1.0)], [0.6, 1.2], [1.0, 1.0]),
    "one_hole_boundary": ([(1.5, 1.375)], [0.7], [1.0]),  # centred on the hole
}


def _mixture_integral(poly, means, sigmas, weights):
    return sum(
        w * oracle.gaussian_polygon_integral(poly, m, (s * s) * np.eye(2))
        for m, s, w in zip(means, sigmas, weights, strict=True)
    )


@pytest.mark.parametrize("key", sorted(MIXTURES))
def test_gaussian_density_coverage_matches_quadrature_bracket(key):
    """H_φ = ∫_U φ / ∫_A φ lies between the Green's-theorem integrals over U_in and U_out."""
    env, pos, radii = _scenario(key)
    means, sigmas, weights = MIXTURES[key]
    phi = gaussian_mixture(env, means, sigmas, weights)
    z = _mixture_integral(env.polygon, means, sigmas, weights)
    # the reference quadrature is accurate to ~1e-12; the library's default resolves to ~1e-10
    assert phi.total == pytest.approx(z, rel=1e-9)
    h = coverage(env, pos, radii, density=phi)
    u_in, u_out = _bracket(key)
    lo = _mixture_integral(u_in, means, sigmas, weights) / z
    hi = _mixture_integral(u_out, means, sigmas, weights) / z
    assert hi - lo < 1e-4
    assert lo - 1e-9 <= h <= hi + 1e-9, (lo, h, hi)


@pytest.mark.parametrize("key", sorted(MIXTURES))
def test_gaussian_density_coverage_matches_monte_carlo(key):
    """An estimator sharing nothing with Green's theorem: sample q from the (unnormalised) mixture on R²;
    H_φ = P(q ∈ U) / P(q ∈ A).  With N = 400 000 samples the standard error of the ratio is
    ≈ sqrt(H(1 − H) / (N·P(A))) ≲ 1.6e-3 for P(A) ≥ 0.25; the test allows 5 standard errors
    (a false failure once in ~3 million runs; the seed is fixed, so the outcome is deterministic).
    """
    env, pos, radii = _scenario(key)
    means, sigmas, weights = (np.asarray(v, float) for v in MIXTURES[key])
    phi = gaussian_mixture(env, means, sigmas, weights)
    h = coverage(env, pos, radii, density=phi)
    rng = np.random.default_rng(12345)
    n = 400_000
    comp = rng.choice(len(means), size=n, p=weights / weights.sum())
    q = means[comp] + sigmas[comp, None] * rng.standard_normal((n, 2))
    in_a = shapely.contains_xy(env.polygon, q[:, 0], q[:, 1])
    u_in, _ = _bracket(key)
    in_u = shapely.contains_xy(u_in, q[:, 0], q[:, 1])
    n_a = int(in_a.sum())
    assert n_a > 0.25 * n
    est = in_u.sum() / n_a
    se = math.sqrt(max(est * (1 - est), 1e-6) / n_a)
    assert abs(h - est) <= 5 * se, (h, est, se)


@pytest.mark.parametrize("key", ["square_two", "comb_teeth", "one_hole_boundary"])
def test_linear_density_coverage_matches_polygon_moments(key):
    """φ ∝ 1 + x (positive on these domains): ∫_P (1 + x) = |P|(1 + x̄_P) from shapely's centroid."""
    env, pos, radii = _scenario(key)
    phi = Density(lambda x, y: 1.0 + x, env)

    def integral(poly):
        return poly.area * (1.0 + poly.centroid.x) if poly.area > 0 else 0.0

    z = integral(env.polygon)
    assert phi.total == pytest.approx(z, rel=1e-9)
    h = coverage(env, pos, radii, density=phi)
    u_in, u_out = _bracket(key)
    # 1e-9: the library integrates the non-Gaussian Φ by Gauss–Legendre panels (documented ~1e-10)
    assert integral(u_in) / z - 1e-9 <= h <= integral(u_out) / z + 1e-9


# -- random environments ----------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(case=environment_and_point(), frac=st.floats(0.02, 0.8))
def test_random_disc_area_matches_closed_form(case, frac):
    env, _kind, p = case
    r = frac * env.diameter
    ref, _ = oracle.visibility_polygon(env, p)
    assert visibility_disc(env, p, r).area == pytest.approx(
        oracle.circle_polygon_area(ref, p, r), rel=1e-9, abs=1e-12 * r * r
    )


@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_random_coverage_is_inside_the_polygon_bracket(data):
    env = data.draw(environments())
    robots = data.draw(st.lists(points_in(env), min_size=1, max_size=4))
    pos = [q for _kind, q in robots]
    radii = data.draw(st.lists(st.floats(0.05, 0.6), min_size=len(pos), max_size=len(pos)))
    radii = [f * env.diameter for f in radii]
    inner, outer = [], []
    for q, r in zip(pos, radii, strict=True):
        vp, _ = oracle.visibility_polygon(env, q)
        i_gon, o_gon = oracle.disc_polygons(q, r, 1024)
        inner.append(vp.intersection(i_gon))
        outer.append(vp.intersection(o_gon))
    lo = shapely.union_all(inner).area / env.area
    hi = shapely.union_all(outer).area / env.area
    assert lo - 1e-12 <= coverage(env, pos, radii) <= hi + 1e-12


# Three robots of a depot run in tests/data/held-out-office.json: robot 0 stands in a door 8e-8
# above the line of the corridor's top wall, so its frontier past the jamb (17.4, 14.5) runs along
# that wall, within the side tests' step of it for half a metre; robot 2 sees the wall itself.
# Robot 1's polygon, whose disc meets only robot 2's, split robot 2's wall there and not robot 0's
# frontier, each disc handed the stretch to the other, and H lost 0.48 m² (4.9e-4 of |A|).
_DOOR = [
    (18.52438789641964, 14.500000078754109),
    (15.00000000093073, 5.150000000002692),
    (14.614819972249537, 12.99780083157774),
]
_DOOR_RADII = [4.0, 5.5, 5.5]


def test_a_frontier_grazing_a_wall_is_counted_once():
    """H of the three against the bracketing 1024-gon overlays, and each robot's share of H against
    its exclusive area (a separate kernel): a boundary two discs share within the side tests' step
    must be kept by exactly one of them, whichever other discs split it."""
    from sim.geometry.environment import Environment
    from sim.geometry.union import pack
    from sim.geometry.visibility_bound import exclusive_area

    env = Environment.from_file(pathlib.Path(__file__).parents[1] / "data" / "held-out-office.json")
    h = coverage(env, _DOOR, _DOOR_RADII)
    inner, outer = [], []
    for q, r in zip(_DOOR, _DOOR_RADII, strict=True):
        vp = oracle.visibility_polygon(env, q)[0]
        i_gon, o_gon = oracle.disc_polygons(q, r, 1024)
        inner.append(vp.intersection(i_gon))
        outer.append(vp.intersection(o_gon))
    lo, hi = shapely.union_all(inner).area / env.area, shapely.union_all(outer).area / env.area
    assert lo - 1e-12 <= h <= hi + 1e-12, (lo, h, hi)
    packed = pack([visibility(env, q) for q in _DOOR], _DOOR_RADII)
    for i in range(3):
        rest = [j for j in range(3) if j != i]
        share = h - coverage(env, [_DOOR[j] for j in rest], [_DOOR_RADII[j] for j in rest])
        # both are sums of Green's terms over a few hundred m²: 1e-12 of |A| is their round-off (a
        # stretch handed to the wrong disc, or to neither, showed as 3e-11 to 4.9e-4 here)
        assert abs(share - exclusive_area(packed, i, rest, env.diameter)[0] / env.area) < 1e-12


def test_a_circle_touching_a_wall_inside_another_disc_is_not_the_boundary():
    """Robot 0's circle touches the wall y = 10 from 1e-10 below it, inside robot 1's disc, which
    runs along that wall.  The side tests stepped over the wall from the top of robot 0's circle and
    took its whole arc inside robot 1 for the union's boundary: H came out 0.287, above the sum of
    the two discs (0.126 + 0.149).  Against the bracketing 4096-gon overlays (they differ by 8e-8
    of |A|; 1e-12 is the round-off of the sums)."""
    from sim.geometry.environment import Environment

    env = Environment([(0, 0), (10, 0), (10, 10), (0, 10)])
    x = [(5.0, 7.9999999998963105), (4.690016659757521, 8.955657964241368)]
    r = [2.0, 2.5]
    h = coverage(env, x, r)
    brackets = [oracle.disc_polygons(q, ri, 4096) for q, ri in zip(x, r, strict=True)]
    lo = shapely.union_all([b[0] for b in brackets]).intersection(env.polygon).area / env.area
    hi = shapely.union_all([b[1] for b in brackets]).intersection(env.polygon).area / env.area
    assert lo - 1e-12 <= h <= hi + 1e-12, (lo, h, hi)
