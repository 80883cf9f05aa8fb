"""The coverage objective H(X) (eq. 2): the φ-weighted area of the union of visibility discs.

Method
------
H is computed from the boundary of the covered union U = ∪ C_i, by Green's
theorem, without ever approximating a circle.  ∂U is made of the pieces of
each ∂C_i (segments and arcs of circle i) that no other disc covers: for every
piece of ∂C_i the breakpoints where it crosses circle j or ∂VP_j are found in
closed form, and each sub-piece is kept when the point just outside it is in no
other C_j.  A piece shared by two discs with the same inner side (a wall seen
by both, or two coincident robots) is kept once, by the lowest robot index:
the point just inside it must not be covered by a robot of lower index.

For the uniform density ½∮(x dy − y dx) is exact on every piece.  For a
density φ, ∫_U φ = ∮_{∂U} Φ dy with Φ(x, y) = ∫_{x₀}^{x} φ(s, y) ds, evaluated
in closed form for Gaussian mixtures (erf) and by Gauss–Legendre quadrature
along each piece.

The exposed pieces are also exactly what the gradient of H needs (eq. 29):
∂V_i ∩ ∂B_i are the exposed arcs of circle i, and P_i (eq. 16) the exposed
frontier pieces; ``controllers.visibility_power`` uses them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numba
import numpy as np

from sim.environment import Environment
from sim.visibility import ArcRegion, Visibility, visibility, visibility_disc

__all__ = [
    "Density",
    "Exposed",
    "GaussianMixture",
    "coverage",
    "exposed_boundary",
    "gaussian_mixture",
    "max_coverage",
    "visibility_discs",
]

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)


@numba.vectorize(["float64(float64)"], cache=True)
def erf(x):
    return math.erf(x)


# ---------------------------------------------------------------------------
# Densities
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Density:
    """A density φ(x, y) ≥ 0 on A, normalised by the library so that ∫_A φ = 1.

    Parameters
    ----------
    func : callable
        Vectorised ``func(x, y) -> array`` with x, y arrays of equal shape.
    env : Environment
        The domain over which φ is normalised.
    panels : int
        Gauss–Legendre panels (24 nodes each) per unit of length along x for the
        inner integral Φ.  The default resolves features down to ~0.02 of A's
        size to ~1e-10 relative; ``Density`` is tested against a dense grid.

    Examples
    --------
    >>> env = Environment([(0, 0), (2, 0), (2, 1), (0, 1)])
    >>> phi = Density(lambda x, y: 1.0 + x, env)
    >>> round(phi.total, 12)  # ∫_A (1 + x) = 2 + 2
    4.0
    >>> round(float(phi(1.0, 0.5)), 12)  # normalised: (1 + 1) / 4
    0.5
    """

    func: Callable
    env: Environment
    panels: int = 64
    total: float = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "total", 1.0)
        total = float(_polygon_integral(self, self.env))
        if not (total > 0 and math.isfinite(total)):
            raise ValueError(f"density integrates to {total} over {self.env.name!r}; it must be positive")
        object.__setattr__(self, "total", total)

    def __call__(self, x, y):
        return np.asarray(self.func(np.asarray(x, float), np.asarray(y, float)), float) / self.total

    def primitive_x(self, x, y):
        """Φ(x, y) = ∫_{x₀}^{x} φ(s, y) ds with x₀ the left edge of A (normalised)."""
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        x0 = self.env.bounds[0]
        span = np.maximum(x - x0, 0.0)
        n = max(
            1, int(math.ceil(self.panels * float(np.max(span, initial=0.0)) / max(self.env.diameter, 1e-300)))
        )
        edges = np.linspace(0.0, 1.0, n + 1)
        lo, hi = edges[:-1], edges[1:]
        t = (0.5 * (hi - lo)[:, None] * _GL_NODES[None, :] + 0.5 * (hi + lo)[:, None]).ravel()
        w = (0.5 * (hi - lo)[:, None] * _GL_WEIGHTS[None, :]).ravel()
        s = x0 + span[..., None] * t
        vals = self.func(s, np.broadcast_to(y[..., None], s.shape))
        return (np.asarray(vals, float) * w).sum(-1) * span / self.total


@dataclass(frozen=True, eq=False)
class GaussianMixture(Density):
    """φ = Σ_k w_k N(μ_k, σ_k² I), with Φ in closed form (erf).

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> phi = gaussian_mixture(env, means=[(0.5, 0.5)], sigmas=[0.1])
    >>> round(phi.total, 6)  # almost all of the Gaussian lies in the square
    1.0
    """

    means: np.ndarray = None
    sigmas: np.ndarray = None
    weights: np.ndarray = None

    def primitive_x(self, x, y):
        x = np.asarray(x, float)[..., None]
        y = np.asarray(y, float)[..., None]
        mx, my = self.means[:, 0], self.means[:, 1]
        s = self.sigmas
        x0 = self.env.bounds[0]
        gy = np.exp(-0.5 * ((y - my) / s) ** 2) / (s * math.sqrt(2 * math.pi))
        ix = 0.5 * (erf((x - mx) / (s * math.sqrt(2))) - erf((x0 - mx) / (s * math.sqrt(2))))
        return (self.weights * gy * ix).sum(-1) / self.total


def gaussian_mixture(env: Environment, means, sigmas, weights=None) -> GaussianMixture:
    """A normalised mixture of isotropic Gaussians on A.

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> phi = gaussian_mixture(env, [(0.2, 0.2), (0.8, 0.8)], [0.1, 0.2], [1.0, 2.0])
    >>> bool(phi(0.8, 0.8) > phi(0.5, 0.2))
    True
    """
    means = np.atleast_2d(np.asarray(means, float))
    sigmas = np.broadcast_to(np.asarray(sigmas, float), (len(means),)).copy()
    weights = np.ones(len(means)) if weights is None else np.asarray(weights, float)
    if means.shape[1] != 2 or len(weights) != len(means):
        raise ValueError("gaussian_mixture: means must be (k, 2) with one sigma and weight per mean")
    if (sigmas <= 0).any() or (weights < 0).any() or weights.sum() <= 0:
        raise ValueError("gaussian_mixture: sigmas must be positive and weights non-negative, not all zero")

    def func(x, y):
        d2 = (x[..., None] - means[:, 0]) ** 2 + (y[..., None] - means[:, 1]) ** 2
        return (weights * np.exp(-0.5 * d2 / sigmas**2) / (2 * math.pi * sigmas**2)).sum(-1)

    return GaussianMixture(func, env, means=means, sigmas=sigmas, weights=weights)


def _segments_integral(density: Density, P, Q) -> float:
    """∫ Φ dy along segments P→Q (Gauss–Legendre, 24 nodes, several panels per long segment)."""
    if len(P) == 0:
        return 0.0
    t = 0.5 * (_GL_NODES + 1.0)
    pts = P[:, None, :] + (Q - P)[:, None, :] * t[None, :, None]
    vals = density.primitive_x(pts[..., 0], pts[..., 1])
    return float(((vals * 0.5 * _GL_WEIGHTS).sum(1) * (Q[:, 1] - P[:, 1])).sum())


def _arcs_integral(density: Density, center, r, arcs) -> float:
    """∫ Φ dy along arcs of the circle (center, r); dy = r cos θ dθ."""
    if len(arcs) == 0:
        return 0.0
    t0, t1 = arcs[:, 0], arcs[:, 1]
    # Panels of at most π/8 keep 24-node Gauss–Legendre at round-off for smooth Φ.
    total = 0.0
    for a, b in zip(t0, t1, strict=True):
        n = max(1, math.ceil((b - a) / (math.pi / 8)))
        e = np.linspace(a, b, n + 1)
        lo, hi = e[:-1, None], e[1:, None]
        th = 0.5 * (hi - lo) * _GL_NODES + 0.5 * (hi + lo)
        w = 0.5 * (hi - lo) * _GL_WEIGHTS
        x = center[0] + r * np.cos(th)
        y = center[1] + r * np.sin(th)
        total += float((density.primitive_x(x, y) * r * np.cos(th) * w).sum())
    return total


def _polygon_integral(density: Density, env: Environment) -> float:
    e = env.edges
    return _segments_integral(density, e[:, 0], e[:, 1])


# ---------------------------------------------------------------------------
# Exposed boundary of the union of visibility discs
# ---------------------------------------------------------------------------


@numba.njit(cache=True)
def _in_polygon(qx, qy, V, start, stop):
    inside = False
    j = stop - 1
    for k in range(start, stop):
        ay = V[j, 1]
        by = V[k, 1]
        if (ay > qy) != (by > qy):
            xs = V[j, 0] + (qy - ay) * (V[k, 0] - V[j, 0]) / (by - ay)
            if xs > qx:
                inside = not inside
        j = k
    return inside


@numba.njit(cache=True)
def _covered(qx, qy, cx, cy, cr, V, vstart, limit):
    """Whether q lies in C_j for some j < limit (open disc, polygon by even-odd)."""
    for j in range(limit):
        dx = qx - cx[j]
        dy = qy - cy[j]
        if dx * dx + dy * dy < cr[j] * cr[j]:
            if _in_polygon(qx, qy, V, vstart[j], vstart[j + 1]):
                return True
    return False


@numba.njit(cache=True)
def _segment_breaks(P0, P1, Q0, Q1, cx, cy, cr, V, vstart, nj, out):
    """Parameters t ∈ (0, 1) where segment P→Q crosses a circle j or an edge of VP_j."""
    n = 0
    dx = Q0 - P0
    dy = Q1 - P1
    a = dx * dx + dy * dy
    for j in range(nj):
        if math.isfinite(cr[j]):
            fx = P0 - cx[j]
            fy = P1 - cy[j]
            b = fx * dx + fy * dy
            c = fx * fx + fy * fy - cr[j] * cr[j]
            disc = b * b - a * c
            if disc > 0.0:
                sq = math.sqrt(disc)
                for t in ((-b - sq) / a, (-b + sq) / a):
                    if 0.0 < t < 1.0:
                        out[n] = t
                        n += 1
        s0 = vstart[j]
        s1 = vstart[j + 1]
        k0 = s1 - 1
        for k in range(s0, s1):
            ex = V[k, 0] - V[k0, 0]
            ey = V[k, 1] - V[k0, 1]
            den = dx * ey - dy * ex
            if den != 0.0:
                wx = V[k0, 0] - P0
                wy = V[k0, 1] - P1
                t = (wx * ey - wy * ex) / den
                u = (wx * dy - wy * dx) / den
                # Generous in u: an extra breakpoint only splits a piece, a missed one merges two.
                if 0.0 < t < 1.0 and -1e-9 <= u <= 1.0 + 1e-9:
                    out[n] = t
                    n += 1
            k0 = k
    return n


@numba.njit(cache=True)
def _arc_breaks(ox, oy, r, t0, t1, cx, cy, cr, V, vstart, nj, out):
    """Angles in (t0, t1) where the arc of circle (o, r) crosses a circle j or an edge of VP_j."""
    n = 0
    for j in range(nj):
        if math.isfinite(cr[j]):
            dx = cx[j] - ox
            dy = cy[j] - oy
            d = math.hypot(dx, dy)
            if d > 0.0:
                cosa = (r * r + d * d - cr[j] * cr[j]) / (2.0 * r * d)
                if -1.0 < cosa < 1.0:
                    phi = math.atan2(dy, dx)
                    al = math.acos(cosa)
                    for th in (phi - al, phi + al):
                        for w in (-2.0, 0.0, 2.0):
                            tt = th + w * math.pi
                            if t0 < tt < t1:
                                out[n] = tt
                                n += 1
        s0 = vstart[j]
        s1 = vstart[j + 1]
        k0 = s1 - 1
        for k in range(s0, s1):
            px = V[k0, 0] - ox
            py = V[k0, 1] - oy
            ex = V[k, 0] - V[k0, 0]
            ey = V[k, 1] - V[k0, 1]
            a = ex * ex + ey * ey
            b = px * ex + py * ey
            c = px * px + py * py - r * r
            disc = b * b - a * c
            if disc > 0.0:
                sq = math.sqrt(disc)
                for u in ((-b - sq) / a, (-b + sq) / a):
                    if -1e-9 <= u <= 1.0 + 1e-9:
                        th = math.atan2(py + u * ey, px + u * ex)
                        for w in (-2.0, 0.0, 2.0):
                            tt = th + w * math.pi
                            if t0 < tt < t1:
                                out[n] = tt
                                n += 1
            k0 = k
    return n


@numba.njit(cache=True)
def _exposed_kernel(seg, arcs, ox, oy, r, cx, cy, cr, V, vstart, n_lower, eps):
    """Exposed sub-pieces of one disc's boundary.

    ``cx, cy, cr, V, vstart`` describe the other discs C_j (centres, radii and
    VP vertex runs); the first ``n_lower`` of them have a lower robot index.
    Returns (segment piece index, t0, t1) rows and (θ0, θ1) rows.
    """
    nj = cx.shape[0]
    buf = np.empty(2 * nj + 2 * V.shape[0] + 4)
    seg_out = np.empty((0, 3))
    rows = []
    for s in range(seg.shape[0]):
        P0 = seg[s, 0, 0]
        P1 = seg[s, 0, 1]
        Q0 = seg[s, 1, 0]
        Q1 = seg[s, 1, 1]
        L = math.hypot(Q0 - P0, Q1 - P1)
        if L == 0.0:
            continue
        nlx = -(Q1 - P1) / L * eps
        nly = (Q0 - P0) / L * eps
        n = _segment_breaks(P0, P1, Q0, Q1, cx, cy, cr, V, vstart, nj, buf)
        ts = np.sort(buf[:n])
        prev = 0.0
        for q in range(n + 1):
            nx_ = ts[q] if q < n else 1.0
            if nx_ > prev:
                tm = 0.5 * (prev + nx_)
                mx = P0 + tm * (Q0 - P0)
                my = P1 + tm * (Q1 - P1)
                if not _covered(mx - nlx, my - nly, cx, cy, cr, V, vstart, nj):
                    if not _covered(mx + nlx, my + nly, cx, cy, cr, V, vstart, n_lower):
                        rows.append((float(s), prev, nx_))
            prev = nx_
    if len(rows) > 0:
        seg_out = np.empty((len(rows), 3))
        for q in range(len(rows)):
            seg_out[q, 0] = rows[q][0]
            seg_out[q, 1] = rows[q][1]
            seg_out[q, 2] = rows[q][2]
    arc_rows = []
    for s in range(arcs.shape[0]):
        t0 = arcs[s, 0]
        t1 = arcs[s, 1]
        n = _arc_breaks(ox, oy, r, t0, t1, cx, cy, cr, V, vstart, nj, buf)
        ts = np.sort(buf[:n])
        prev = t0
        for q in range(n + 1):
            nx_ = ts[q] if q < n else t1
            if nx_ > prev:
                tm = 0.5 * (prev + nx_)
                ux = math.cos(tm)
                uy = math.sin(tm)
                if not _covered(ox + (r + eps) * ux, oy + (r + eps) * uy, cx, cy, cr, V, vstart, nj):
                    if not _covered(ox + (r - eps) * ux, oy + (r - eps) * uy, cx, cy, cr, V, vstart, n_lower):
                        arc_rows.append((prev, nx_))
            prev = nx_
    arc_out = np.empty((len(arc_rows), 2))
    for q in range(len(arc_rows)):
        arc_out[q, 0] = arc_rows[q][0]
        arc_out[q, 1] = arc_rows[q][1]
    return seg_out, arc_out


@dataclass(frozen=True, eq=False)
class Exposed:
    """The pieces of ∂C_i on the boundary of the covered union (each kept by one robot).

    Attributes
    ----------
    segments : ndarray, shape (s, 2, 2)
        Exposed straight pieces, oriented with C_i on the left.
    labels : ndarray, shape (s,)
        The edge of ∂A each lies on, or ``FRONTIER`` (then it belongs to P_i, eq. 16).
    arcs : ndarray, shape (a, 2)
        Exposed arcs of circle i, angle intervals: ∂V_i ∩ ∂B_i of eq. (22).
    """

    center: np.ndarray
    radius: float
    segments: np.ndarray
    labels: np.ndarray
    arcs: np.ndarray


def _pack_discs(discs_vis):
    """Centres, radii and concatenated VP vertex runs for the kernel."""
    cx = np.array([v.point[0] for v, _ in discs_vis], float)
    cy = np.array([v.point[1] for v, _ in discs_vis], float)
    cr = np.array([r for _, r in discs_vis], float)
    if discs_vis:
        V = np.ascontiguousarray(np.concatenate([v.vertices for v, _ in discs_vis]))
        vstart = np.concatenate([[0], np.cumsum([len(v.vertices) for v, _ in discs_vis])]).astype(np.int64)
    else:
        V = np.empty((0, 2))
        vstart = np.zeros(1, np.int64)
    return cx, cy, cr, V, vstart


def exposed_boundary(disc: ArcRegion, lower, higher, scale: float = 1.0) -> Exposed:
    """The pieces of ∂``disc`` that no other visibility disc covers.

    Parameters
    ----------
    disc : ArcRegion
        C_i, from :func:`sim.visibility.visibility_disc`.
    lower, higher : sequence of (Visibility, radius)
        The other robots whose discs may overlap C_i, with lower and with higher
        index than i (the lower ones win ties on shared boundary pieces).
    scale : float
        A length of the order of A's diameter; the side tests step 1e-9·scale
        off each piece to decide which side is covered.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> a = visibility(env, (1.5, 2.0)); b = visibility(env, (2.5, 2.0))
    >>> ex = exposed_boundary(visibility_disc(env, a.point, 1.0, a), [], [(b, 1.0)])
    >>> ex.arcs.round(12).tolist()  # the arc of circle a outside circle b, split at ±π
    [[-3.14159265359, -1.047197551197], [1.047197551197, 3.14159265359]]
    """
    others = list(lower) + list(higher)
    cx, cy, cr, V, vstart = _pack_discs(others)
    r = disc.radius
    seg_rows, arcs = _exposed_kernel(
        np.ascontiguousarray(disc.segments, dtype=float).reshape(-1, 2, 2),
        np.ascontiguousarray(disc.arcs, dtype=float).reshape(-1, 2),
        float(disc.center[0]),
        float(disc.center[1]),
        float(r) if math.isfinite(r) else 0.0,
        cx,
        cy,
        cr,
        V,
        vstart,
        len(lower),
        1e-9 * scale,
    )
    idx = seg_rows[:, 0].astype(np.int64)
    P = disc.segments[idx, 0]
    D = disc.segments[idx, 1] - P
    t0 = seg_rows[:, 1:2]
    t1 = seg_rows[:, 2:3]
    start = np.where(t0 == 0.0, P, P + t0 * D)
    end = np.where(t1 == 1.0, disc.segments[idx, 1], P + t1 * D)
    return Exposed(disc.center, r, np.stack([start, end], axis=1), disc.labels[idx], arcs)


def _overlapping(positions, radii, i) -> np.ndarray:
    d = np.hypot(*(positions - positions[i]).T)
    mask = d < radii[i] + radii
    mask[i] = False
    return np.flatnonzero(mask)


def effective_radii(env: Environment, radii) -> np.ndarray:
    """Radii with ``inf`` replaced by R_∞ = 2·diam(A), which exceeds diam(conv A) (study 5)."""
    r = np.asarray(radii, dtype=float)
    return np.where(np.isinf(r), 2.0 * env.diameter, r)


def _check(env, positions, radii):
    x = np.asarray(positions, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if len(r) != len(x):
        raise ValueError(f"{len(x)} positions but {len(r)} radii")
    for i in range(len(x)):
        if not np.isfinite(x[i]).all():
            raise ValueError(f"robot {i}: position {x[i].tolist()} is not finite")
        if not r[i] > 0:
            raise ValueError(f"robot {i}: sensing radius must be positive, got {r[i]}")
    return x, r


def visibility_discs(env: Environment, positions, radii, visibilities=None) -> list[ArcRegion]:
    """C_i for every robot (unlimited radii become R_∞, which changes nothing inside A)."""
    x, r = _check(env, positions, radii)
    r = effective_radii(env, r)
    vis = visibilities or [_vis(env, p, i) for i, p in enumerate(x)]
    return [visibility_disc(env, p, ri, v) for p, ri, v in zip(x, r, vis, strict=True)]


def _vis(env, p, i) -> Visibility:
    try:
        return visibility(env, p)
    except ValueError as exc:
        raise ValueError(f"robot {i}: {exc}") from None


def exposed_all(env: Environment, positions, radii, visibilities=None) -> list[Exposed]:
    """The exposed boundary pieces of every robot's visibility disc."""
    x, r = _check(env, positions, radii)
    r = effective_radii(env, r)
    vis = visibilities or [_vis(env, p, i) for i, p in enumerate(x)]
    discs = [visibility_disc(env, p, ri, v) for p, ri, v in zip(x, r, vis, strict=True)]
    out = []
    for i in range(len(x)):
        nb = _overlapping(x, r, i)
        lower = [(vis[j], r[j]) for j in nb if j < i]
        higher = [(vis[j], r[j]) for j in nb if j > i]
        out.append(exposed_boundary(discs[i], lower, higher, env.diameter))
    return out


def _green_uniform(ex: Exposed, o) -> float:
    """½∮(x dy − y dx) over the exposed pieces, coordinates relative to o (twice-area / 2)."""
    P = ex.segments[:, 0] - o
    Q = ex.segments[:, 1] - o
    total = float(np.sum(P[:, 0] * Q[:, 1] - P[:, 1] * Q[:, 0]))
    if len(ex.arcs):
        a, b = ex.center - o
        r = ex.radius
        t0, t1 = ex.arcs[:, 0], ex.arcs[:, 1]
        total += float(
            np.sum(r * a * (np.sin(t1) - np.sin(t0)) - r * b * (np.cos(t1) - np.cos(t0)) + r * r * (t1 - t0))
        )
    return 0.5 * total


def coverage(env: Environment, positions, radii, density: Density | None = None) -> float:
    """H(X) (eq. 2): the φ-weighted area covered by the visibility discs.

    With the default uniform density φ = 1/|A| it is the covered fraction of A.

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (n, 2)
    radii : array_like, shape (n,)
        Sensing radii; ``math.inf`` for unlimited sensors.
    density : Density, optional
        A normalised density (``∫_A φ = 1``); see :func:`gaussian_mixture`.

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> h = coverage(env, [(1.5, 2.0), (2.5, 2.0)], [1.0, 1.0])
    >>> lens = 2 * math.acos(0.5) - 2 * 0.5 * math.sqrt(1 - 0.25)  # overlap of two unit discs, d = 1
    >>> abs(h * 16 - (2 * math.pi - lens)) < 1e-12
    True
    """
    exposed = exposed_all(env, positions, radii)
    o = env.outer.mean(axis=0)
    if density is None:
        return sum(_green_uniform(ex, o) for ex in exposed) / env.area
    total = 0.0
    for ex in exposed:
        total += _segments_integral(density, ex.segments[:, 0], ex.segments[:, 1])
        if len(ex.arcs):
            total += _arcs_integral(density, ex.center, ex.radius, ex.arcs)
    return total


def max_coverage(env: Environment, radii) -> float:
    """C_max = min(Σ|B_i| / |A|, 1), the bound of Section 4 (unlimited radii give 1).

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> round(max_coverage(env, [0.2, 0.3]), 12) == round(math.pi * 0.13, 12)
    True
    """
    r = np.asarray(radii, dtype=float)
    if np.isinf(r).any():
        return 1.0
    return float(min(math.pi * float(np.sum(r * r)) / env.area, 1.0))
