"""The labels and tolerances of the geometry layer, each defined once.

Every tolerance is relative (to diam(A), to a radius, or an angle in radians)
and sits a few orders of magnitude above the round-off of the coordinates,
and far below any feature of A.  The compiled kernels read these as
compile-time constants.

Examples
--------
>>> FRONTIER, LENGTH_TOL * 100.0 < 1e-6
(-1, True)
"""

from __future__ import annotations

import math

__all__ = [
    "ARC_SLACK",
    "CLOSURE",
    "EDGE_SLACK",
    "FRONTIER",
    "KINK_TURN",
    "LENGTH_TOL",
    "LIMITED_FULL_SHARE",
    "LIMITED_MIN_VERTICES",
    "ON_BOUNDARY",
    "TANGENT_TOL",
    "TOUCH_TOL",
    "TWO_PI",
]

FRONTIER = -1
"""Edge label of a frontier piece (on ∂VP but not on ∂A, eq. 16); wall pieces carry the edge index ≥ 0."""

CLOSURE = -2
"""Edge label of a piece of a range-limited visibility polygon that closes it beyond its exact range:
neither a wall nor a frontier (see ``sim.geometry.kernels.local_sweep``)."""

TWO_PI = 2.0 * math.pi

ON_BOUNDARY = 1e-14
"""Times (max |coordinate| + diam(A)): a point this close to ∂A is on it for the visibility sweep, a few
ulps above the rounding of coordinates translated to the query point; two vertices this close are one
vertex (cleaning merges them, since the sweep cannot tell them apart)."""

LENGTH_TOL = 1e-9
"""Times diam(A): the side tests step this far off a boundary piece, and a point this close to a
line (or a frontier) counts as on it."""

EDGE_SLACK = 1e-9
"""Slack in the edge parameter u ∈ [0, 1] of the crossing tests: an extra breakpoint only splits a
piece, a missed one could merge two, so the tests are generous."""

ARC_SLACK = 1e-12
"""Radians: a turn about a circle's centre below this is round-off, not an arc."""

TOUCH_TOL = 1e-12
"""Times the radius: a piece of a segment this short inside a disc is a vertex touching the circle
from outside, not a crossing."""

TANGENT_TOL = 1e-12
"""Times the larger radius: circles this close to tangent do not cross (consecutive sources of one
geodesic disc are tangent by construction, and a pair of near-coincident crossings gives slivers)."""

KINK_TURN = 1e-9
"""Radians: a right turn of a visibility polygon's boundary by less than this is a round-off kink of
a straight wall, not a reflex corner."""


LIMITED_MIN_VERTICES = 200
"""Environments with fewer vertices always take the full visibility sweep: there the range-limited one
(``sim.geometry.kernels.local_sweep``) saves less than its index and its checks cost."""

LIMITED_FULL_SHARE = 0.5
"""A range-limited sweep that would take in more than this share of all edges runs the full sweep."""
