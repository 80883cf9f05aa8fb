"""Independent reference geometry for the tests (never imports ``sim.geometry.visibility`` or ``sim.geometry.union``).

Everything here is written from first principles and is deliberately slow and simple:

* :func:`first_hit` - how far a ray from ``p`` stays inside the closed domain A, decided with *exact*
  orientation predicates (a floating-point filter with a :class:`fractions.Fraction` fallback), so grazing
  rays, rays through vertices and points on the boundary are classified exactly.
* :func:`visibility_polygon` - a brute-force visibility polygon VP(p) (eq. 3) built from :func:`first_hit`
  in every angular wedge between consecutive vertex directions, plus its frontier intervals (eq. 16).
* :func:`radial` - the radial function of a star-shaped shapely polygon.
* :func:`circle_polygon_area` - |P ∩ B(c, r)| in closed form (true circular arcs).
* :func:`disc_polygons` - inscribed / circumscribed regular N-gons bracketing a disc.
* :func:`gaussian_polygon_integral` - ∫_P N(q; μ, Σ) dq by Green's theorem (1-D quadrature on edges).

The ray predicate
-----------------
For a ray ``p + t d`` (t ≥ 0) and a closed polygonal domain whose rings have the domain on the left, the
visible length is ``sup{t : [p, p + t d] ⊂ A}``.  The ray leaves A only at a boundary point where the
direction ``d`` points out of A locally, so that supremum is the smallest such "exit event":

* an edge ``a → b`` crossed at an interior point with ``a`` strictly right and ``b`` strictly left of the ray
  (the ray passes from the left/inside of the edge to its right/outside);
* a vertex ``v`` exactly on the ray whose closed interior wedge (from ``w − v`` counter-clockwise to
  ``u − v``, ``u``/``w`` its neighbours) does not contain ``d``.  A ray that grazes a reflex vertex
  with both incident edges on one side has ``d`` inside that wedge and does not stop; a ray running along
  an edge stays in the closed set A.

Every sign that decides an event is computed exactly; only the reported distance is rounded.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import shapely
from shapely.geometry import Polygon

__all__ = [
    "central_differences",
    "circle_polygon_area",
    "disc_polygons",
    "first_hit",
    "first_hits",
    "frontier_intervals",
    "gaussian_polygon_integral",
    "radial",
    "vertex_angles",
    "visibility_polygon",
    "visibility_region",
]

# Relative size of the rounding error of a 2x2 determinant of float differences is below 3.4e-16
# (Shewchuk's ccwerrboundA); anything within this much larger margin is recomputed exactly.
_FILTER = 1e-14


# -- exact predicates ---------------------------------------------------------------------------------


def _exact_cross(u1, u2, w1, w2) -> int:
    ux = Fraction(float(u1[0])) - Fraction(float(u2[0]))
    uy = Fraction(float(u1[1])) - Fraction(float(u2[1]))
    wx = Fraction(float(w1[0])) - Fraction(float(w2[0]))
    wy = Fraction(float(w1[1])) - Fraction(float(w2[1]))
    v = ux * wy - uy * wx
    return (v > 0) - (v < 0)


def _exact_dot(u1, u2, w1, w2) -> int:
    ux = Fraction(float(u1[0])) - Fraction(float(u2[0]))
    uy = Fraction(float(u1[1])) - Fraction(float(u2[1]))
    wx = Fraction(float(w1[0])) - Fraction(float(w2[0]))
    wy = Fraction(float(w1[1])) - Fraction(float(w2[1]))
    v = ux * wx + uy * wy
    return (v > 0) - (v < 0)


def _signs(kind, u1, u2, w1, w2):
    """Exact signs (and float values) of cross/dot((u1 − u2), (w1 − w2)), broadcast over leading axes."""
    u1, u2, w1, w2 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (u1, u2, w1, w2)))
    ux, uy = u1[..., 0] - u2[..., 0], u1[..., 1] - u2[..., 1]
    wx, wy = w1[..., 0] - w2[..., 0], w1[..., 1] - w2[..., 1]
    if kind == "cross":
        p1, p2 = ux * wy, -(uy * wx)
        exact = _exact_cross
    else:
        p1, p2 = ux * wx, uy * wy
        exact = _exact_dot
    val = p1 + p2
    sign = np.array(np.sign(val), dtype=np.int8)
    ambiguous = np.abs(val) <= _FILTER * (np.abs(p1) + np.abs(p2))
    for idx in map(tuple, np.argwhere(ambiguous)):
        sign[idx] = exact(u1[idx], u2[idx], w1[idx], w2[idx])
    return sign, val


# -- rays against rings --------------------------------------------------------------------------------


def _ring_arrays(rings):
    verts, nxt, prv = [], [], []
    start = 0
    for r in rings:
        r = np.asarray(r, dtype=float)
        k = len(r)
        idx = np.arange(start, start + k)
        verts.append(r)
        nxt.append(np.roll(idx, -1))
        prv.append(np.roll(idx, 1))
        start += k
    return np.concatenate(verts), np.concatenate(nxt), np.concatenate(prv)


def _rings_of(env_or_rings):
    return env_or_rings.rings if hasattr(env_or_rings, "rings") else tuple(env_or_rings)


def first_hits(env, p, thetas=None, directions=None):
    """Visible length along many rays from ``p``; see :func:`first_hit`.

    Parameters
    ----------
    env : Environment or sequence of rings
        Rings must have the domain on their left (outer counter-clockwise, holes clockwise).
    p : array_like, shape (2,)
        A point of the closed domain.
    thetas : array_like, optional
        Ray angles (radians); the direction is ``(cos θ, sin θ)`` in floating point.
    directions : array_like, shape (n, 2), optional
        Direction vectors used exactly as given (need not be unit); lengths are returned in true distance.

    Returns
    -------
    dist : ndarray, shape (n,)
        ``sup{t : [p, p + t·d̂] ⊂ A}``.
    feature : list
        What stopped each ray: ``("edge", i)`` (edge i of the concatenated rings, from vertex i to its
        successor) or ``("vertex", j)``.

    Examples
    --------
    >>> square = [[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]]
    >>> first_hits(square, (1.0, 1.0), directions=[(1.0, 0.0), (1.0, 1.0)])[0].round(12).tolist()
    [1.0, 1.414213562373]
    """
    rings = _rings_of(env)
    V, nxt, prv = _ring_arrays(rings)
    p = np.asarray(p, dtype=float).reshape(2)
    if directions is None:
        th = np.atleast_1d(np.asarray(thetas, dtype=float))
        D = np.stack([np.cos(th), np.sin(th)], axis=1)
    else:
        D = np.atleast_2d(np.asarray(directions, dtype=float))
    n = len(D)
    dd = (D**2).sum(1)
    zero = np.zeros(2)

    # side of every vertex w.r.t. every ray line: sign cross(d, v − p)
    sv, cv = _signs("cross", D[:, None, :], zero, V[None, :, :], p)
    sa, sb = sv, sv[:, nxt]
    # sign cross(a − p, b − a): ≥ 0 means the crossing point of the ray line lies at t ≥ 0
    ce, _ = _signs("cross", V, p, V[nxt], V)
    exits = (sa < 0) & (sb > 0) & (ce[None, :] >= 0)

    t_best = np.full(n, np.inf)
    feat = [None] * n
    if exits.any():
        va, vb = cv, cv[:, nxt]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.clip(va / (va - vb), 0.0, 1.0)
        a, b = V[None, :, :], V[nxt][None, :, :]
        q = a + s[..., None] * (b - a)
        t = np.maximum(((q - p) * D[:, None, :]).sum(-1) / dd[:, None], 0.0)
        t = np.where(ce[None, :] == 0, 0.0, t)
        t = np.where(exits, t, np.inf)
        j = np.argmin(t, axis=1)
        t_best = t[np.arange(n), j]
        feat = [("edge", int(jj)) if math.isfinite(tb) else None for jj, tb in zip(j, t_best, strict=True)]

    # vertices exactly on a ray: exit unless d lies in the closed interior wedge
    turn = _signs("cross", V, V[prv], V[nxt], V)[0]
    ii, jj = np.nonzero(sv == 0)
    if len(ii):
        d, v, u, w = D[ii], V[jj], V[prv[jj]], V[nxt[jj]]
        ds, dv = _signs("dot", v, p, d, zero)
        c1 = _signs("cross", w, v, d, zero)[0]  # d left of the outgoing edge
        c2 = _signs("cross", d, zero, u, v)[0]  # d right of the reversed incoming edge
        tj = turn[jj]
        inside = np.where(tj > 0, (c1 >= 0) & (c2 >= 0), np.where(tj < 0, (c1 >= 0) | (c2 >= 0), c1 >= 0))
        t = np.where(ds == 0, 0.0, dv / dd[ii])
        for i, j, tv in zip(
            ii[(ds >= 0) & ~inside], jj[(ds >= 0) & ~inside], t[(ds >= 0) & ~inside], strict=True
        ):
            if tv < t_best[i]:
                t_best[i] = tv
                feat[i] = ("vertex", int(j))
    if not np.isfinite(t_best).all():
        bad = int(np.flatnonzero(~np.isfinite(t_best))[0])
        raise ValueError(f"ray {D[bad].tolist()} from {p.tolist()} never leaves the domain: p is outside it")
    return t_best * np.sqrt(dd), feat


def first_hit(env, p, theta) -> float:
    """Distance along the ray from ``p`` at angle ``theta`` to the first point where it leaves A.

    A ray through a vertex whose incident edges are both on one side (a grazed reflex vertex) does not
    stop; for ``p`` on ∂A the result is 0 when the direction points out of A locally.

    Examples
    --------
    >>> from sim.geometry.environment import Environment
    >>> L = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> first_hit(L, (0.5, 0.5), 0.0), first_hit(L, (1.0, 1.5), 0.0), first_hit(L, (1.0, 1.5), math.pi)
    (1.5, 0.0, 1.0)
    """
    return float(first_hits(env, p, thetas=[theta])[0][0])


def radial(polygon, p, theta):
    """Distance from ``p`` to the boundary of a star-shaped (w.r.t. ``p``) polygon along ``theta``.

    For a polygon star-shaped from ``p`` the ray meets the boundary once beyond ``p`` (plus at ``p``
    itself when ``p`` is on the boundary), so the radial distance is the largest ray/edge intersection
    parameter, or 0 when the ray points outward from a boundary ``p``.  ``theta`` may be an array.

    Examples
    --------
    >>> sq = Polygon([(0, 0), (2, 0), (2, 2), (0, 2)])
    >>> radial(sq, (0.0, 0.0), [0.0, math.pi / 4, math.pi]).round(12).tolist()
    [2.0, 2.828427124746, 0.0]
    """
    if len(polygon.interiors):
        raise ValueError(
            "radial() expects a polygon without holes (a visibility polygon is simply connected)"
        )
    ring = np.asarray(polygon.exterior.coords, dtype=float)[:-1]
    a, b = ring, np.roll(ring, -1, axis=0)
    th = np.atleast_1d(np.asarray(theta, dtype=float))
    D = np.stack([np.cos(th), np.sin(th)], axis=1)[:, None, :]
    e = (b - a)[None]
    ap = (a - np.asarray(p, dtype=float))[None]
    denom = D[..., 0] * e[..., 1] - D[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ap[..., 0] * e[..., 1] - ap[..., 1] * e[..., 0]) / denom
        s = (ap[..., 0] * D[..., 1] - ap[..., 1] * D[..., 0]) / denom
    # 1e-12 in the edge parameter: rays are kept ≥1e-9 rad from vertex directions, so genuine hits
    # are far from an edge end, and this only absorbs rounding for hits that land on a vertex.
    ok = (denom != 0) & (s >= -1e-12) & (s <= 1 + 1e-12)
    out = np.maximum(np.where(ok, t, -np.inf).max(axis=1), 0.0)
    return out if np.ndim(theta) else float(out[0])


def vertex_angles(env, p, extra=()) -> np.ndarray:
    """Sorted directions (radians, in (−π, π]) from ``p`` to every vertex of A (and ``extra`` points) ≠ p."""
    pts = np.concatenate([np.asarray(env.vertices, float), np.asarray(extra, float).reshape(-1, 2)])
    d = pts - np.asarray(p, dtype=float)
    keep = np.any(d != 0, axis=1)
    return np.sort(np.arctan2(d[keep, 1], d[keep, 0]))


def _ray_line(p, theta, a, b) -> float:
    """Parameter t of ray p + t(cos θ, sin θ) on the line through a, b."""
    d = np.array([math.cos(theta), math.sin(theta)])
    e = b - a
    return float(((a[0] - p[0]) * e[1] - (a[1] - p[1]) * e[0]) / (d[0] * e[1] - d[1] * e[0]))


def visibility_polygon(env, p, merge=1e-13):
    """Brute-force visibility polygon VP(p) (eq. 3) and the ray limits at every vertex direction.

    Between two consecutive vertex directions the first boundary point met is on one fixed edge, found
    with :func:`first_hits` along the middle ray; VP's boundary in that wedge is that edge's line between
    the two bounding rays.  Directions closer than ``merge`` radians are treated as one.

    Returns
    -------
    polygon : shapely Polygon
    limits : list of (theta, t_before, t_after)
        For each vertex direction θ (increasing), the visible length just clockwise (θ−) and just
        counter-clockwise (θ+) of it.

    Examples
    --------
    >>> from sim.geometry.environment import Environment
    >>> L = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> round(visibility_polygon(L, (1.5, 0.5))[0].area, 12)
    2.5
    """
    p = np.asarray(p, dtype=float).reshape(2)
    pts, limits = _vp_ring(env, p, merge)
    poly = Polygon(pts)
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
        poly = max(getattr(poly, "geoms", [poly]), key=lambda g: g.area)
    return poly, limits


def _vp_ring(env, p, merge):
    """The ray limits of :func:`visibility_polygon` as a ring of points, and the limits themselves."""
    ang = vertex_angles(env, p)
    ang = ang[np.concatenate([[True], np.diff(ang) > merge])]
    if len(ang) > 1 and ang[0] + 2 * math.pi - ang[-1] <= merge:
        ang = ang[:-1]
    lo = ang
    hi = np.append(ang[1:], ang[0] + 2 * math.pi)
    mids = 0.5 * (lo + hi)
    dist, feat = first_hits(env, p, thetas=mids)
    V, nxt, _ = _ring_arrays(env.rings)
    pts, limits_after, limits_before = [], [], []
    for k in range(len(lo)):
        kind_idx = feat[k]
        if dist[k] == 0.0:
            t0 = t1 = 0.0
        elif kind_idx[0] == "edge":
            i = kind_idx[1]
            t0 = _ray_line(p, lo[k], V[i], V[nxt[i]])
            t1 = _ray_line(p, hi[k], V[i], V[nxt[i]])
        else:  # a sliver wedge whose middle ray happens to stop at a vertex
            t0 = t1 = float(dist[k])
        pts.append(p + t0 * np.array([math.cos(lo[k]), math.sin(lo[k])]))
        pts.append(p + t1 * np.array([math.cos(hi[k]), math.sin(hi[k])]))
        limits_after.append(t0)  # just after lo[k]
        limits_before.append(t1)  # just before hi[k]
    limits = []
    for k in range(len(lo)):
        before = limits_before[k - 1]
        limits.append((float(lo[k]), float(before), float(limits_after[k])))
    return pts, limits


def visibility_region(env, p, merge=1e-13):
    """Brute-force VP(p) with nothing dropped: a Polygon, or at a pinch a MultiPolygon of fans.

    The ring of :func:`visibility_polygon` (the one-sided ray limits at every vertex direction, in
    angular order) passes through ``p`` once per wedge of A when ``p`` is a point where rings touch;
    ``shapely.make_valid`` splits it into its fans, and all of them are kept.

    Examples
    --------
    >>> from sim.geometry.environment import Environment
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]])
    >>> reg = visibility_region(env, (2.0, 0.0))
    >>> reg.geom_type, round(reg.area, 12)
    ('MultiPolygon', 4.0)
    """
    p = np.asarray(p, dtype=float).reshape(2)
    ring = Polygon(_vp_ring(env, p, merge)[0])
    if ring.is_valid:
        return ring
    parts = shapely.get_parts(shapely.make_valid(ring))
    parts = shapely.get_parts(shapely.union_all(parts[shapely.get_type_id(parts) != 1]))  # drop lines
    return shapely.union_all([g for g in parts if g.geom_type == "Polygon"])


def frontier_intervals(env, p, limits=None, tol=None):
    """Frontier pieces of VP(p): ``(theta, t_near, t_far)`` along rays where the two limits differ.

    Along a vertex direction the points between the two one-sided limits are visible on one side only;
    those not lying on an edge of A collinear with the ray form ∂VP \\ ∂A (eq. 16).

    Examples
    --------
    >>> from sim.geometry.environment import Environment
    >>> L = Environment([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> [tuple(round(v, 9) for v in f) for f in frontier_intervals(L, (1.5, 0.5))]
    [(2.35619449, 0.707106781, 2.121320344)]
    """
    p = np.asarray(p, dtype=float).reshape(2)
    if limits is None:
        limits = visibility_polygon(env, p)[1]
    if tol is None:
        tol = 1e-9 * env.diameter
    edges = env.edges
    out = []
    for theta, tb, ta in limits:
        lo_t, hi_t = min(tb, ta), max(tb, ta)
        if hi_t - lo_t <= tol:
            continue
        d = np.array([math.cos(theta), math.sin(theta)])
        rel = edges - p
        off = np.abs(rel[..., 0] * d[1] - rel[..., 1] * d[0])
        along = rel @ d
        on_line = (off <= tol).all(axis=1)
        pieces = [(lo_t, hi_t)]
        for e in np.flatnonzero(on_line):
            s0, s1 = sorted(along[e])
            new = []
            for u0, u1 in pieces:
                if s1 <= u0 or s0 >= u1:
                    new.append((u0, u1))
                    continue
                if s0 > u0:
                    new.append((u0, s0))
                if s1 < u1:
                    new.append((s1, u1))
            pieces = new
        out.extend((theta, u0, u1) for u0, u1 in pieces if u1 - u0 > tol)
    return out


# -- discs ------------------------------------------------------------------------------------------------


def _segment_disc_area(a, b, r) -> float:
    """Signed area of triangle(0, a, b) ∩ B(0, r).

    Split [a, b] where it crosses the circle |a + s(b − a)| = r.  A piece inside the disc contributes its
    triangle with the origin, ½ a×b; a piece outside contributes the circular sector it subtends,
    ½ r² ∠(a, b) (signed).  Both are exact for their piece, so the sum is exact up to rounding.
    """
    e = b - a
    A = float(e @ e)
    if A == 0.0:
        return 0.0
    B = float(a @ e)
    C = float(a @ a) - r * r
    disc = B * B - A * C
    cuts = [0.0]
    if disc > 0:
        sq = math.sqrt(disc)
        for s in sorted(((-B - sq) / A, (-B + sq) / A)):
            if 0.0 < s < 1.0:
                cuts.append(s)
    cuts.append(1.0)
    total = 0.0
    for s0, s1 in itertools.pairwise(cuts):
        p0, p1 = a + s0 * e, a + s1 * e
        mid = 0.5 * (p0 + p1)
        cr = float(p0[0] * p1[1] - p0[1] * p1[0])
        # strict: a tangent edge touches the disc at one point only and subtends a sector
        if float(mid @ mid) < r * r:
            total += 0.5 * cr
        else:
            total += 0.5 * r * r * math.atan2(cr, float(p0 @ p1))
    return total


def circle_polygon_area(polygon, center, r) -> float:
    """|polygon ∩ B(center, r)| in closed form; ``r = inf`` gives the polygon's area.

    Examples
    --------
    >>> sq = Polygon([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    >>> round(circle_polygon_area(sq, (0, 0), 1.0), 12) == round(math.pi, 12)
    True
    >>> circle_polygon_area(sq, (0, 0), math.inf)
    4.0
    """
    if math.isinf(r):
        return float(polygon.area)
    c = np.asarray(center, dtype=float)
    geoms = getattr(polygon, "geoms", [polygon])
    total = 0.0
    for g in geoms:
        g = shapely.geometry.polygon.orient(g, 1.0)
        for ring in [g.exterior, *g.interiors]:
            pts = np.asarray(ring.coords, dtype=float) - c
            for k in range(len(pts) - 1):
                total += _segment_disc_area(pts[k], pts[k + 1], r)
    return total


def disc_polygons(center, r, n=1024):
    """Inscribed and circumscribed regular ``n``-gons of B(center, r): inscribed ⊂ disc ⊂ circumscribed.

    The circumscribed polygon has its vertices at radius r / cos(π/n), so its edges touch the circle.

    Examples
    --------
    >>> inner, outer = disc_polygons((0, 0), 1.0, 1024)
    >>> bool(inner.area < math.pi < outer.area)
    True
    """
    k = np.arange(n)
    ang = 2 * math.pi * k / n
    c = np.asarray(center, dtype=float)
    unit = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    inner = Polygon(c + r * unit)
    outer = Polygon(c + (r / math.cos(math.pi / n)) * unit)
    return inner, outer


# -- Gaussian integrals -----------------------------------------------------------------------------------

_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)
_erfc = np.vectorize(math.erfc, otypes=[float])


def gaussian_polygon_integral(polygon, mean, cov, piece=0.25) -> float:
    """∫_polygon N(q; mean, cov) dq, via Green's theorem after whitening.

    With Σ = L Lᵀ and u = L⁻¹(q − μ) the integral becomes ∫ φ(u₁) φ(u₂) du over the mapped polygon, and
    by Green's theorem ∮ Φ(u₁) φ(u₂) du₂ along its boundary (counter-clockwise; holes clockwise).  Each edge
    is cut into pieces no longer than ``piece`` standard deviations and integrated with 10-point
    Gauss–Legendre, which is accurate to ~1e-13 for such smooth integrands.

    Examples
    --------
    >>> big = Polygon([(-20, -20), (20, -20), (20, 20), (-20, 20)])
    >>> round(gaussian_polygon_integral(big, (0.0, 0.0), [[1.0, 0.3], [0.3, 2.0]]), 12)
    1.0
    """
    L = np.linalg.cholesky(np.asarray(cov, dtype=float))
    Linv = np.linalg.inv(L)
    mu = np.asarray(mean, dtype=float)
    total = 0.0
    for g in getattr(polygon, "geoms", [polygon]):
        if g.is_empty or g.area == 0:
            continue
        g = shapely.geometry.polygon.orient(g, 1.0)
        for ring in [g.exterior, *g.interiors]:
            pts = (np.asarray(ring.coords, dtype=float) - mu) @ Linv.T
            p0, p1 = pts[:-1], pts[1:]
            length = np.linalg.norm(p1 - p0, axis=1)
            m = np.maximum(1, np.ceil(length / piece)).astype(int)
            starts = np.repeat(p0, m, axis=0)
            steps = np.repeat((p1 - p0) / m[:, None], m, axis=0)
            offs = np.concatenate([np.arange(k) for k in m])[:, None]
            a = starts + offs * steps
            s = 0.5 * (_GL_X + 1.0)
            q = a[:, None, :] + s[None, :, None] * steps[:, None, :]
            f = (
                0.5
                * _erfc(-q[..., 0] / math.sqrt(2))
                * np.exp(-0.5 * q[..., 1] ** 2)
                / math.sqrt(2 * math.pi)
            )
            total += float(((f * (0.5 * _GL_W)[None, :]).sum(1) * steps[:, 1]).sum())
    return total


# -- derivatives ----------------------------------------------------------------------------------------


def central_differences(f, x, h: float) -> np.ndarray:
    """∂f/∂x_ik of a scalar function of robot positions, (f(x + h e_ik) − f(x − h e_ik)) / 2h.

    Truncation error O(h²·|f‴|), round-off O(ε·|f|/h): the caller picks h and says why.

    >>> central_differences(lambda y: float((y**2).sum()), np.array([[1.0, 2.0]]), 1e-3).round(9).tolist()
    [[2.0, 4.0]]
    """
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    for i, k in itertools.product(range(len(x)), range(2)):
        xp, xm = x.copy(), x.copy()
        xp[i, k] += h
        xm[i, k] -= h
        out[i, k] = (f(xp) - f(xm)) / (2 * h)
    return out
