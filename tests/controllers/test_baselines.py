"""The comparison laws: Euclidean power diagram, the paper's law at r = ∞ (eq. 34), geodesic power diagram."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely

import controllers
from controllers.base import local_views
from controllers.euclidean_power import EuclideanPowerController, euclidean_gradient
from controllers.geodesic_power import GeodesicPowerController
from controllers.paper_unlimited import PaperUnlimitedController
from controllers.rollout import rollout
from controllers.visibility_power import VisibilityPowerController, gradient
from sim.geometry.environment import Environment
from sim.geometry.geodesic import geodesic_coverage, geodesic_gradient
from sim.geometry.sampling import uniform_points
from sim.geometry.union import coverage, gaussian_mixture
from tests.support.catalogue import environment
from tests.support.oracle import central_differences, gaussian_polygon_integral

SQUARE = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], name="square4")
L_ROOM = Environment([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)], name="L_room")
LAWS = [EuclideanPowerController, PaperUnlimitedController, GeodesicPowerController]


def make(cls, env, **kw):
    fields = {f.name for f in dataclasses.fields(cls)}
    return cls(env=env, **kw) if "env" in fields else cls(**kw)


# -- the Euclidean law ------------------------------------------------------------------------------------


def union_polygon(env, x, r):
    # 4·4096 chords per circle: sagitta r·(π/16384)²/2 ≈ 1.8e-8·r.
    discs = [shapely.Point(p).buffer(ri, quad_segs=4096) for p, ri in zip(x, r, strict=True)]
    return shapely.union_all(discs).intersection(env.polygon)


def fd_union(env, x, r, measure, h):
    return central_differences(lambda y: measure(union_polygon(env, y, r)), x, h)


@pytest.mark.parametrize("name", ["square", "L", "holes", "rooms"])
def test_euclidean_law_is_the_gradient_of_the_clipped_disc_union(name):
    """u equals the central difference of |∪ B_i ∩ A| / |A| measured on fine shapely polygons.

    With h = 1e-4·diam the truncation error is O(h²·H''') ≲ 1e-7 away from
    tangencies, and the polygons' chord error (sagitta ≈ 2e-8·r, nearly the same
    at x ± h since the chords move with the centres) contributes ≲ 1e-6/|A|; a
    tolerance of 1e-5·max|u| + 1e-6/|A| leaves room for both and none for a wrong arc.
    """
    env = environment(name)
    rng = np.random.default_rng(3)
    for _ in range(2):
        x = uniform_points(env, 4, rng)
        r = rng.uniform(0.1, 0.4, 4) * env.diameter
        g = euclidean_gradient(env, x, r)
        fd = fd_union(env, x, r, lambda p: p.area / env.area, 1e-4 * env.diameter)
        assert np.abs(g - fd).max() <= 1e-5 * np.abs(g).max() + 1e-6 / env.area, (x.tolist(), r.tolist())


def test_euclidean_law_with_a_gaussian_mixture():
    env = environment("holes")
    rng = np.random.default_rng(8)
    means = uniform_points(env, 2, rng)
    sig = np.array([0.15, 0.25]) * env.diameter
    phi = gaussian_mixture(env, means, sig)
    x = uniform_points(env, 3, rng)
    r = rng.uniform(0.15, 0.35, 3) * env.diameter

    def mass(poly):
        # The mixture of sim.geometry.union, integrated by the independent oracle (Green's theorem per Gaussian).
        # φ = Σ_k N(μ_k, σ_k² I) / total (unit weights).
        return sum(
            gaussian_polygon_integral(poly, m, s * s * np.eye(2)) for m, s in zip(means, sig, strict=True)
        ) / (phi.total)

    g = euclidean_gradient(env, x, r, phi)
    fd = fd_union(env, x, r, mass, 1e-4 * env.diameter)
    # Same error budget as the uniform case, with φ ≤ max φ in place of 1/|A|.
    assert np.abs(g - fd).max() <= 1e-5 * np.abs(g).max() + 1e-6 * float(phi(*means.T).max())


def test_euclidean_law_equals_the_paper_law_in_a_convex_room():
    """Remark 3, eq. (33): with no occlusion the two laws are one."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        x = uniform_points(SQUARE, 5, rng)
        r = rng.uniform(0.3, 1.5, 5)
        # Two exact closed forms of the same arcs: agreement to round-off.
        assert euclidean_gradient(SQUARE, x, r) == pytest.approx(gradient(SQUARE, x, r), abs=1e-13)


def test_euclidean_law_ignores_walls_and_occlusion():
    """In the L, a disc reaching round the corner keeps its unseen arc: it differs from the paper's law."""
    x, r = [(3.0, 1.0)], [2.5]
    e, v = euclidean_gradient(L_ROOM, x, r), gradient(L_ROOM, x, r)
    assert np.abs(e - v).max() > 1e-3


def test_euclidean_controller_is_local_and_matches_the_global_gradient():
    env = environment("rooms")
    rng = np.random.default_rng(6)
    x = uniform_points(env, 8, rng)
    r = rng.uniform(0.05, 0.25, 8) * env.diameter
    law = EuclideanPowerController(gain=1.0, max_speed=math.inf, env=env)
    g = euclidean_gradient(env, x, r)
    for view in local_views(env, x, r):
        assert law.gradient(view) == pytest.approx(g[view.index], abs=1e-15)


def test_euclidean_coincident_equal_robots_counted_once():
    x, r = [(1.0, 1.0), (1.0, 1.0)], [0.5, 0.5]
    g = euclidean_gradient(SQUARE, x, r)
    assert g[1].tolist() == [0.0, 0.0]
    assert g[0] == pytest.approx(euclidean_gradient(SQUARE, x[:1], r[:1])[0], abs=1e-15)


def test_unlimited_euclidean_disc_has_no_arc():
    g = euclidean_gradient(SQUARE, [(1.0, 1.0), (3.0, 3.0)], [math.inf, 1.0])
    assert g.tolist() == [[0.0, 0.0], [0.0, 0.0]]  # the unlimited disc covers B_1 too


# -- the paper's law with unlimited range, eq. (34) ----------------------------------------------------


def hand_eq34(view):
    """Σ −n_o (‖p_b − p_r‖² − ‖p_a − p_r‖²) / (2‖p_r − x‖) / |A| over the frontiers of a lone robot."""
    x = view.position
    vp = view.visibility.polygon
    u = np.zeros(2)
    for f in view.visibility.frontiers:
        t = (f.b - f.a) / np.linalg.norm(f.b - f.a)
        # p_r, p_a, p_b are collinear with x (eq. 16)
        assert abs(t[0] * (f.a - x)[1] - t[1] * (f.a - x)[0]) <= 1e-9 * np.linalg.norm(f.a - x)
        n = np.array([t[1], -t[0]])
        mid = 0.5 * (f.a + f.b)
        probe = 1e-7 * np.linalg.norm(f.b - f.a)
        if vp.contains(shapely.Point(mid + probe * n)):
            n = -n  # n_o points out of VP, into the shadow
        assert vp.contains(shapely.Point(mid - probe * n))
        u += (
            -n
            * (np.sum((f.b - f.reflex) ** 2) - np.sum((f.a - f.reflex) ** 2))
            / (2 * np.linalg.norm(f.reflex - x))
        )
    return u / view.area


@pytest.mark.parametrize("name", ["L", "comb", "holes", "rooms", "spiral"])
def test_unlimited_law_is_eq34_for_a_lone_robot(name):
    env = environment(name)
    rng = np.random.default_rng(9)
    law = PaperUnlimitedController(gain=1.0, max_speed=math.inf)
    for x in uniform_points(env, 5, rng):
        view = local_views(env, [x], [math.inf])[0]
        # Same closed form, summed in a different order.
        assert law.gradient(view) == pytest.approx(hand_eq34(view), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("name", ["L", "holes", "rooms"])
def test_unlimited_law_is_the_gradient_of_unlimited_h(name):
    env = environment(name)
    rng = np.random.default_rng(10)
    x = uniform_points(env, 3, rng)
    law = PaperUnlimitedController(gain=1.0, max_speed=math.inf)
    inf = [math.inf] * 3
    # Views of unlimited sensors: B_c^i (radius r_i + R_max) then holds every robot.
    u = np.array([law.gradient(v) for v in local_views(env, x, inf)])
    h = 1e-5 * env.diameter
    fd = central_differences(lambda y: coverage(env, y, inf), x, h)
    # Exact H on both sides; 1e-6 relative covers the O(h²) truncation and round-off / h.
    assert np.abs(u - fd).max() <= 1e-6 * max(np.abs(u).max(), 1.0)


def test_unlimited_law_is_zero_in_a_convex_room():
    law = PaperUnlimitedController(gain=1.0, max_speed=1.0)
    for view in local_views(SQUARE, [(1.0, 1.0), (3.0, 2.5)], [0.5, 0.5]):
        assert law(view).tolist() == [0.0, 0.0]


def test_unlimited_law_equals_the_paper_law_with_unlimited_radii():
    env = environment("holes")
    rng = np.random.default_rng(12)
    x = uniform_points(env, 4, rng)
    views = local_views(env, x, [math.inf] * 4)
    ours = PaperUnlimitedController(gain=2.0, max_speed=0.3, max_turn_rate=0.5)
    paper = VisibilityPowerController(gain=2.0, max_speed=0.3, max_turn_rate=0.5)
    for view in views:
        assert ours(view) == pytest.approx(paper(view), abs=1e-15)


# -- the geodesic law ------------------------------------------------------------------------------------


def test_geodesic_controller_is_local_and_matches_the_global_gradient():
    env = environment("holes")
    rng = np.random.default_rng(13)
    x = uniform_points(env, 8, rng)
    r = rng.uniform(0.05, 0.3, 8) * env.diameter
    law = GeodesicPowerController(gain=1.0, max_speed=math.inf, env=env)
    g = geodesic_gradient(env, x, r)
    for view in local_views(env, x, r):
        assert law.gradient(view) == pytest.approx(g[view.index], abs=1e-15)


def test_geodesic_law_equals_the_euclidean_law_in_a_convex_room():
    rng = np.random.default_rng(14)
    x = uniform_points(SQUARE, 5, rng)
    r = rng.uniform(0.3, 1.5, 5)
    # Convex A: one source per robot, the same arcs, the same closed form.
    assert geodesic_gradient(SQUARE, x, r) == pytest.approx(euclidean_gradient(SQUARE, x, r), abs=1e-13)


# -- the interface -------------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", LAWS)
def test_law_is_a_frozen_dataclass_called_on_a_local_view(cls):
    law = make(cls, L_ROOM, gain=2.0, max_speed=0.05)
    assert dataclasses.is_dataclass(law)
    with pytest.raises(dataclasses.FrozenInstanceError):
        law.gain = 3.0
    views = local_views(L_ROOM, [(3.0, 1.0), (1.0, 3.0)], [1.6, 1.2])
    for view in views:
        u = law(view)
        assert u.shape == (2,) and np.isfinite(u).all()
        assert np.linalg.norm(u) <= 0.05 * (1 + 1e-12)
        g = law.gradient(view)
        if np.linalg.norm(2.0 * g) > 0.05:  # the limit keeps the direction
            assert u == pytest.approx(0.05 * g / np.linalg.norm(g), rel=1e-12)


@pytest.mark.parametrize("cls", LAWS)
def test_law_does_not_push_a_boundary_robot_out(cls):
    # Robot 0 on the wall x = 0, pushed towards it by its neighbour: the projection (eqs. 30-31) keeps u_x ≥ 0.
    law = make(cls, L_ROOM, gain=1.0, max_speed=math.inf)
    view = local_views(L_ROOM, [(0.0, 1.0), (0.6, 1.0)], [1.0, 1.0])[0]
    u = law(view)
    assert u[0] >= 0.0


@pytest.mark.parametrize("cls", LAWS)
@pytest.mark.parametrize(
    "kw, error, message",
    [
        ({"gain": 0.0}, ValueError, "gain must be a positive finite number, got 0.0"),
        ({"gain": math.nan}, ValueError, "gain must be a positive finite number"),
        ({"gain": "1"}, TypeError, "gain must be a number, got '1'"),
        ({"max_speed": -1.0}, ValueError, "max_speed must be positive, got -1.0"),
        ({"max_speed": True}, TypeError, "max_speed must be a number, got True"),
    ],
)
def test_bad_parameters_are_named(cls, kw, error, message):
    with pytest.raises(error) as info:
        make(cls, L_ROOM, **kw)
    assert cls.__name__ in str(info.value) and message in str(info.value)


@pytest.mark.parametrize("cls", LAWS)
def test_law_rejects_what_is_not_a_local_view(cls):
    with pytest.raises(
        TypeError, match=f"{cls.__name__} must be called on a controllers.base.LocalView, got dict"
    ):
        make(cls, L_ROOM)({"position": (1.0, 1.0)})


@pytest.mark.parametrize("cls", [EuclideanPowerController, GeodesicPowerController])
def test_map_based_laws_need_the_map(cls):
    view = local_views(L_ROOM, [(3.0, 1.0)], [1.0])[0]
    with pytest.raises(ValueError, match=f"{cls.__name__} needs the map of A: construct it with env="):
        cls()(view)
    with pytest.raises(TypeError, match="env must be an Environment, got str"):
        cls(env="L_room")


@pytest.mark.parametrize("cls", [EuclideanPowerController, GeodesicPowerController])
def test_map_based_laws_reject_a_view_from_another_map(cls):
    view = local_views(SQUARE, [(3.0, 3.0)], [1.0])[0]  # (3, 3) is outside the L
    with pytest.raises(
        ValueError, match=r"robot 0: position \[3.0, 3.0\] is outside the environment 'L_room'"
    ):
        cls(env=L_ROOM)(view)


@pytest.mark.parametrize(
    "kind, cls",
    [
        ("euclidean-power", EuclideanPowerController),
        ("paper-unlimited", PaperUnlimitedController),
        ("geodesic-power", GeodesicPowerController),
    ],
)
def test_registry_builds_the_baselines(kind, cls):
    law = controllers.make(kind, {"gain": 2.0, "max_speed": 0.1})
    assert type(law) is cls and law.gain == 2.0 and law.max_speed == 0.1
    with pytest.raises(ValueError, match="unknown parameter 'speed'"):
        controllers.make(kind, {"speed": 1.0})


@pytest.mark.parametrize("name", ["rooms", "holes"])
def test_geodesic_law_raises_its_own_objective_along_a_rollout(name):
    """The discrete-time analogue of Theorem 1 for the baseline: H_g never falls along a kinematic rollout."""
    env = environment(name)
    rng = np.random.default_rng(3)
    x = uniform_points(env, 6, rng)
    r = rng.uniform(0.05, 0.2, 6) * env.diameter
    law = GeodesicPowerController(gain=2.0, max_speed=0.05 * env.diameter, env=env)
    run = rollout(env, x, r, law, steps=30, dt=0.05)
    hg = np.array([geodesic_coverage(env, p, r) for p in run.positions])
    assert all(env.contains(p) for p in run.positions.reshape(-1, 2))
    assert np.diff(hg).min() >= -1e-12  # exact H_g; 1e-12 is its round-off
    assert hg[-1] > hg[0]
