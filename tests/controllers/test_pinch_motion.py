"""A robot at or next to a pinch: the projection of eqs. (30-31) and the kinematic step.

At a pinch (a point where two rings of ∂A touch) A has several wedges.  The feasible directions of a
robot at the pinch are those into any of them; the projected gradient is the nearest feasible
direction; and no motion passes from one wedge into another through the pinch.

Oracles: the wedges of A at a pinch from the exact ray test of :mod:`tests.support.oracle`
(:func:`tests.support.geodesic_oracle.wedges_at`); the nearest feasible direction by brute force over
directions sampled in every wedge; the exact H of :func:`sim.geometry.union.coverage`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.base import local_view, project_at_boundary
from controllers.rollout import clip_step, rollout
from controllers.visibility_power import VisibilityPowerController
from sim.geometry.environment import Environment
from sim.geometry.geodesic import pinches
from tests.support.geodesic_oracle import inside_wedge, wedges_at
from tests.support.pinches import PINCHES, pinch_domain, pinch_vertices

NAMES = sorted(PINCHES)

# H is a Green's-theorem sum of O(100) terms with coordinates O(10): its round-off is ~1e-15 of |A|;
# 1e-12 leaves a wide margin and is far below the loss of a wedge's fan (~1e-2 of |A| and more).
ROUND_OFF = 1e-12


def _wedge_of(wedges, P, q, slack=0.0) -> int:
    """The oracle wedge that the direction from P to q lies in (closed, widened by ``slack`` rad), or -1.

    The direction of q − P is rounded by up to a few ulps of the coordinates over |q − P|; that is
    added to the slack (the obstacle sectors between the wedges are wider than 10°).
    """
    th = math.atan2(q[1] - P[1], q[0] - P[0])
    slack += 8 * np.finfo(float).eps * float(np.abs(P).max() + 1.0) / max(math.hypot(*(q - P)), 1e-300)
    for k, (t0, w) in enumerate(wedges):
        rel = (th - t0) % (2 * math.pi)
        if rel <= w + slack or rel >= 2 * math.pi - slack:
            return k
    return -1


def _pinches():
    return [(name, P) for name in NAMES for P in pinch_vertices(pinch_domain(name))]


def _id(c):
    return f"{c[0]}-{c[1][0]:g},{c[1][1]:g}"


# -- the projection at a pinch --------------------------------------------------------------------------


@pytest.mark.parametrize("case", _pinches(), ids=_id)
def test_projection_at_a_pinch_is_the_nearest_direction_into_a_wedge(case):
    name, P = case
    env = pinch_domain(name)
    wedges = wedges_at(env, P)
    assert len(wedges) >= 2
    view = local_view(env, [P], [0.3 * env.diameter], 0)
    # every direction into a wedge, sampled densely (the walls exactly as the oracle finds them)
    th = np.concatenate([t0 + np.linspace(0.0, w, 20001) for t0, w in wedges])
    e = np.stack([np.cos(th), np.sin(th)], axis=1)
    for a in np.linspace(0.0, 2 * math.pi, 73)[:-1] + 0.01:
        u = 2.0 * np.array([math.cos(a), math.sin(a)])
        p = project_at_boundary(view, u)
        if _wedge_of(wedges, P, P + u, -1e-9) >= 0:
            assert p.tolist() == u.tolist()  # feasible already: kept
            continue
        # feasible (a wall direction, up to the round-off of the projection) ...
        assert not np.any(p) or _wedge_of(wedges, P, P + p, 1e-12) >= 0, (name, a, p.tolist())
        # ... and the nearest one: ‖u − p‖² = ‖u‖² − ‖p‖² is least, i.e. ‖p‖ = max over wedges of (u·e)+
        best = np.max(np.maximum(e @ u, 0.0)) ** 2
        assert float(p @ p) == pytest.approx(best, rel=1e-9, abs=1e-15), (name, a)
        assert float(p @ (u - p)) == pytest.approx(0.0, abs=1e-12)


def test_projection_next_to_a_pinch_is_that_of_its_wall():
    """1e-9 along a wall from the pinch the robot has one wedge, a half-plane: eq. (31) as anywhere."""
    env = pinch_domain("hole_at_outer_edge")
    x = np.array([4.0 + 2.0**-30, 0.0])  # on the floor, right of the hole's tip at (4, 0)
    view = local_view(env, [x], [2.0], 0)
    assert project_at_boundary(view, np.array([-1.0, -1.0])).tolist() == [-1.0, 0.0]  # along the floor
    assert project_at_boundary(view, np.array([-1.0, 1.0])).tolist() == [-1.0, 1.0]  # into the open


# -- the kinematic step --------------------------------------------------------------------------------


def _lines_through(env, P, wedges):
    """Straight moves from one wedge through P into another: (w1, w2, start x, step to P).

    Inside the wedges where a line through P has one side in each; along a wall of w1 whose
    continuation is a wall of w2 (starts at dyadic fractions of the wall, so exactly on it).
    """
    out = []
    walls = []
    for a, b in np.asarray(env.edges, dtype=float):
        for u, v in ((a, b), (b, a)):
            if np.array_equal(u, P):
                walls.append(v - P)
    for w1, (t1, a1) in enumerate(wedges):
        for w2, (t2, a2) in enumerate(wedges):
            if w1 == w2:
                continue
            for shift in (-2 * math.pi, 0.0, 2 * math.pi):
                lo, hi = max(t2, t1 + math.pi + shift), min(t2 + a2, t1 + math.pi + a1 + shift)
                if lo < hi:
                    m = 0.5 * (lo + hi)
                    d = np.array([math.cos(m), math.sin(m)])
                    out += [(w1, w2, P - r * d, r * d) for r in (1e-6, 1e-3, 0.1)]
            for vw in walls:
                back = [u for u in walls if abs(math.atan2(vw[0] * u[1] - vw[1] * u[0], -(vw @ u))) < 1e-12]
                if (
                    back
                    and _wedge_of(wedges, P, P + vw, 1e-12) == w1
                    and _wedge_of(wedges, P, P - vw, 1e-12) == w2
                ):
                    out += [(w1, w2, P + f * vw, -f * vw) for f in (2.0**-20, 2.0**-10, 2.0**-3)]
    return out


@pytest.mark.parametrize("case", _pinches(), ids=_id)
def test_a_step_through_a_pinch_stops_short_of_it(case):
    """Every straight move from one wedge through the pinch into another stops before the pinch."""
    name, P = case
    env = pinch_domain(name)
    wedges = wedges_at(env, P)
    keep = pinches(env).tol
    lines = _lines_through(env, P, wedges)
    for w1, w2, x, to_pinch in lines:
        for step in (to_pinch, 2.0 * to_pinch):  # to the pinch, and as far again beyond it
            end = clip_step(env, x, step)
            assert _wedge_of(wedges, P, end, 1e-9) == w1, (name, w1, w2, x.tolist(), end.tolist())
            # stopped where the move comes within Pinches.tol of P, a few ulps closer at most, or
            # backed off (at most 15 tol) where round-off put that point a hair out of A
            assert keep * (1 - 1e-6) <= math.hypot(*(end - P)) <= 16 * keep
    if not lines:
        assert all(w < math.pi for _, w in wedges)  # no line through P has a side in two wedges


def test_a_step_past_a_pinch_inside_one_wedge_goes_on():
    """Along the straight top face of the two walls of ``two_rooms`` (they touch at (3, 4.25)) and past
    the tip of the spikes inside their 270° wedge: a move passes the pinch, as past any point of A."""
    env = pinch_domain("two_rooms")
    assert clip_step(env, (1.5, 4.125), (3.0, 0.25)).tolist() == [4.5, 4.375]
    env = pinch_domain("spikes_tip_to_tip")
    assert clip_step(env, (6.0, 5.0), (-4.0, -2.0)).tolist() == [2.0, 3.0]
    # and from the pinch itself a robot leaves into the wedge its step points into
    P = np.array([4.0, 4.0])
    for w in wedges_at(env, P):
        q = inside_wedge(env, P, w, 0.1)
        assert clip_step(env, P, q - P).tolist() == (P + (q - P)).tolist()


def _seek(q):
    """A law that heads for q, projected on ∂A (eqs. 30-31) wherever it meets it."""

    def law(view):
        return project_at_boundary(view, 0.5 * (q - view.position))

    return law


@pytest.mark.parametrize("case", _pinches(), ids=_id)
def test_a_robot_seeking_the_far_side_of_a_pinch_never_passes_through_it(case):
    """From one wedge towards a point in another: it slides along a wall into the pinch and stops there.

    This is the motion that would pass through a pinch: straight at the goal until a wall, along the
    wall (projected) into the corner at the pinch, and out at the pinch into the goal's wedge.
    """
    name, P = case
    env = pinch_domain(name)
    wedges = wedges_at(env, P)
    keep = pinches(env).tol
    for w1 in range(len(wedges)):
        for w2 in range(len(wedges)):
            if w1 == w2:
                continue
            x0 = inside_wedge(env, P, wedges[w1], 0.1)
            q = inside_wedge(env, P, wedges[w2], 0.1)
            run = rollout(env, [x0], [1.0], _seek(q), steps=120, dt=0.1)
            pos = run.positions[:, 0]
            near = np.hypot(*(pos - P).T) < 0.5
            assert all(_wedge_of(wedges, P, p) == w1 for p in pos[near]), (name, w1, w2)
            assert np.hypot(*(pos - P).T).min() >= keep * (1 - 1e-6)


@pytest.mark.parametrize("scale, offset", [(1e-2, 0.0), (1e3, 0.0), (1.0, 1e6), (40.0, 3e5)])
def test_a_robot_seeking_the_far_side_of_a_pinch_never_passes_at_any_scale(scale, offset):
    """As above, with the map scaled and moved far from the origin (the stop scales with it)."""
    for name in ("two_holes_at_a_point", "spikes_tip_to_tip"):
        outer, holes = PINCHES[name]

        def moved(ring):
            return [(px * scale + offset, py * scale + offset) for px, py in ring]

        env = Environment(moved(outer), [moved(h) for h in holes], name=name)
        (P,) = pinch_vertices(env)
        wedges = wedges_at(env, P)
        for w1 in range(len(wedges)):
            for w2 in range(len(wedges)):
                if w1 == w2:
                    continue
                x0 = inside_wedge(env, P, wedges[w1], 0.1 * scale)
                q = inside_wedge(env, P, wedges[w2], 0.1 * scale)
                run = rollout(env, [x0], [scale], _seek(q), steps=120, dt=0.1)
                pos = run.positions[:, 0]
                near = np.hypot(*(pos - P).T) < 0.5 * scale
                assert all(_wedge_of(wedges, P, p) == w1 for p in pos[near]), (name, w1, w2)


# -- the paper's law next to a pinch ---------------------------------------------------------------------


@pytest.mark.parametrize("case", _pinches(), ids=_id)
def test_the_law_started_next_to_a_pinch_stays_in_its_wedge_and_h_never_falls(case):
    """One robot at 1e-6, 1e-3 and 0.1 into each wedge, and on a wall 1e-9 from the pinch.

    With the line search the robot's own exact objective, which is H, never falls (neighbours: none);
    the plain law must not cross either.
    """
    name, P = case
    env = pinch_domain(name)
    wedges = wedges_at(env, P)
    starts = [inside_wedge(env, P, w, r) for w in wedges for r in (1e-6, 1e-3, 0.1)]
    for a, b in np.asarray(env.edges, dtype=float):
        if np.array_equal(a, P):
            starts.append(a + 2.0**-30 * (b - a))
    laws = [
        VisibilityPowerController(gain=10.0, max_speed=1.0, max_turn_rate=1.0, line_search=True),
        VisibilityPowerController(gain=10.0, max_speed=1.0, max_turn_rate=1.0),
    ]
    for x0 in starts:
        w0 = _wedge_of(wedges, P, x0, 1e-9)
        for law in laws:
            run = rollout(env, [x0], [0.3 * env.diameter], law, steps=40, dt=0.05)
            pos = run.positions[:, 0]
            near = np.hypot(*(pos - P).T) < 0.5
            assert all(_wedge_of(wedges, P, p, 1e-9) == w0 for p in pos[near]), (name, x0.tolist())
            if law.line_search:
                assert np.diff(run.coverage).min() >= -ROUND_OFF, (name, x0.tolist())


def test_a_robot_at_a_pinch_with_the_line_search_keeps_every_wedge():
    """At a pinch H counts every wedge's fan; any step into one wedge loses the others, so it stays."""
    env = pinch_domain("two_rooms")
    P = np.array([0.0, 4.0])
    law = VisibilityPowerController(gain=10.0, max_speed=1.0, max_turn_rate=1.0, line_search=True)
    run = rollout(env, [P], [3.0], law, steps=10, dt=0.05)
    assert np.diff(run.coverage).min() >= -ROUND_OFF
    assert run.positions[-1, 0].tolist() == P.tolist()
