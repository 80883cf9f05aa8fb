"""Geodesic power cells, as polygons for drawing and for the tessellation benchmark (Fig. 13).

The bisector (g_i + ‖q − s‖)² − r_i² = (g_j + ‖q − s'‖)² − r_j² is a quartic
curve; it is traced as the zero contour of the sampled power difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import contourpy
import numpy as np
import shapely

from sim.errors import InvalidParameter
from sim.geometry.environment import Environment
from sim.geometry.geodesic.discs import GeodesicDisc, geodesic_radii, robot_sources, union_boundary_arcs
from sim.geometry.geodesic.pinches import pinches
from sim.geometry.union import validate_robots

__all__ = ["GeodesicCell", "geodesic_cells"]


@dataclass(frozen=True, eq=False)
class GeodesicCell:
    """The range-limited geodesic power cell of one robot.

    Attributes
    ----------
    index : int
    polygon : shapely geometry
        The cell, approximately (see :func:`geodesic_cells`).
    sources : tuple of SourceDisc
        The robot's geodesic disc.
    arcs : tuple of (lo, hi)
        Exact arcs of ∂GD_i in the cell (on the boundary of ∪ GD_j), per source.
    neighbours : tuple of int
        Robots whose geodesic discs overlap this robot's.
    """

    index: int
    polygon: object
    sources: tuple
    arcs: tuple
    neighbours: tuple

    @property
    def area(self) -> float:
        """|polygon| (approximate, as the polygon is)."""
        return float(self.polygon.area)


def _field(env, sources, qx, qy, r) -> np.ndarray:
    """Geodesic power distance g(q)² − r² at grid points, +inf where no source within reach sees q."""
    g = np.full(qx.shape, np.inf)
    for s in sources:
        dist = np.hypot(qx - s.point[0], qy - s.point[1]) + s.g
        cand = dist < g
        if cand.any():
            cand[cand] = shapely.intersects_xy(s.polygon, qx[cand], qy[cand])
            g = np.where(cand, dist, g)
    return g * g - r * r


def geodesic_cells(
    env: Environment, positions, radii, resolution: float | None = None, max_error: float | None = None
) -> list[GeodesicCell]:
    """The range-limited geodesic power diagram: cell_i = {q ∈ GD_i : g_i² − r_i² ≤ g_j² − r_j² ∀j}.

    The outer boundary of each cell (the arcs of ∂GD_i) is drawn from the
    source discs with chords of sagitta ≤ ``max_error``; the curved bisectors
    between cells are the zero contour (marching squares, linear
    interpolation) of g_i² − r_i² − (g_j² − r_j²) sampled on a square grid of
    spacing ``resolution``, accurate to O(resolution²) where the bisector is
    smooth and to O(resolution) at its kinks and where it meets a wall.  The
    exact arcs used by the control law are in ``GeodesicCell.arcs``.

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (n, 2)
    radii : array_like, shape (n,)
    resolution : float, optional
        Grid spacing; default diam(A)/200.
    max_error : float, optional
        Arc chord sagitta; default diam(A)·1e-4.

    Returns
    -------
    list of GeodesicCell

    Examples
    --------
    >>> env = Environment([(0, 0), (4, 0), (4, 4), (0, 4)])
    >>> cells = geodesic_cells(env, [(1, 2), (3, 2)], [1.0, 1.0])
    >>> [round(c.area, 2) for c in cells], cells[0].neighbours
    ([3.14, 3.14], ())
    """
    x, r = validate_robots(env, positions, radii)
    r = geodesic_radii(env, r)
    n = len(x)
    h = float(resolution) if resolution is not None else env.diameter / 200.0
    eps = float(max_error) if max_error is not None else env.diameter * 1e-4
    if not (h > 0):
        raise InvalidParameter("geodesic_cells", "resolution", f"must be positive, got {resolution!r}")
    discs = [
        GeodesicDisc(env, x[i], float(r[i]), tuple(robot_sources(env, i, x[i], float(r[i]))))
        for i in range(n)
    ]
    src = [s for d in discs for s in d.sources]
    owner = np.array([s.robot for s in src])
    gd_poly = [shapely.intersection(d.to_polygon(eps), env.polygon) for d in discs]
    for p in gd_poly:
        shapely.prepare(p)
    xmin, ymin, xmax, ymax = env.bounds
    nbrs = [[] for _ in range(n)]
    beaten = [[] for _ in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            if np.hypot(*(x[i] - x[j])) >= r[i] + r[j] or not gd_poly[i].intersects(gd_poly[j]):
                continue
            overlap = gd_poly[i].intersection(gd_poly[j])
            if overlap.area == 0.0:
                continue
            nbrs[i].append(j)
            nbrs[j].append(i)
            bx0, by0, bx1, by1 = overlap.bounds
            bx0, by0 = max(bx0 - 2 * h, xmin - h), max(by0 - 2 * h, ymin - h)
            bx1, by1 = min(bx1 + 2 * h, xmax + h), min(by1 + 2 * h, ymax + h)
            gx = np.arange(bx0, bx1 + h, h)
            gy = np.arange(by0, by1 + h, h)
            qx, qy = np.meshgrid(gx, gy)
            # Beyond every kept source's reach the power distance is positive; any common cap keeps
            # the sign of f_ij right wherever one of the two robots is in range.
            cap = 4.0 * max(r[i], r[j]) ** 2
            pi = np.minimum(_field(env, discs[i].sources, qx, qy, r[i]), cap)
            pj = np.minimum(_field(env, discs[j].sources, qx, qy, r[j]), cap)
            inside = shapely.intersects_xy(env.polygon, qx, qy)
            f = _fill_outside(np.where(inside, pi - pj, np.nan))
            gen = contourpy.contour_generator(gx, gy, f, fill_type=contourpy.FillType.OuterOffset)
            pos = _filled_polygons(gen.filled(0.0, np.inf)).intersection(overlap)  # j beats i: f_ij > 0
            beaten[i].append(pos)
            beaten[j].append(overlap.difference(pos))
    polys = []
    for i in range(n):
        poly = gd_poly[i]
        if beaten[i]:
            poly = poly.difference(shapely.union_all(beaten[i]))
        polys.append(poly)
    if len(pinches(env).points) and n > 1:
        polys = _fill_gaps(env, discs, r, gd_poly, polys)
    cells = []
    for i in range(n):
        own = [int(k) for k in np.flatnonzero(owner == i)]
        arcs = union_boundary_arcs(src, own)
        cells.append(GeodesicCell(i, polys[i], discs[i].sources, tuple(arcs), tuple(sorted(nbrs[i]))))
    return cells


def _fill_gaps(env, discs, r, gd_poly, polys) -> list:
    """Give each piece of ∪ GD_i that no cell holds to the robot power-closest at a point of it.

    Next to a pinch the obstacle between two wedges is thinner than any grid, so a
    grid square straddles it and marching squares interpolates the power difference
    across it, from one wedge's values to another's.  Pairwise decisions made there
    can disagree (i yields a sliver to j, j to k, k to i), and the sliver is left to
    no one; it is handed to the robot whose power distance is least at a point of it.
    """
    gaps = shapely.union_all(gd_poly).difference(shapely.union_all(polys))
    polys = list(polys)
    for piece in shapely.get_parts(gaps):
        if piece.area == 0.0:
            continue
        p = piece.point_on_surface()
        qx, qy = np.array([[p.x]]), np.array([[p.y]])
        power = [float(_field(env, d.sources, qx, qy, ri)[0, 0]) for d, ri in zip(discs, r, strict=True)]
        i = int(np.argmin(power))
        polys[i] = polys[i].union(piece)
    return polys


def _fill_outside(f: np.ndarray) -> np.ndarray:
    """Give the NaN samples (outside A) the mean of their known neighbours, sweep after sweep.

    Samples outside A carry no value, but marching squares needs one next to a
    wall; extending the field outwards keeps the zero contour running up to the
    wall, where the cell outline (inside A) clips it.
    """
    f = f.copy()
    # Only squares touching A matter after clipping, and their corners are within √2 spacings of A.
    for _ in range(3):
        bad = np.isnan(f)
        if not bad.any() or bad.all():
            break
        pad = np.pad(np.where(bad, 0.0, f), 1)
        cnt = np.pad((~bad).astype(float), 1)
        s = pad[:-2, 1:-1] + pad[2:, 1:-1] + pad[1:-1, :-2] + pad[1:-1, 2:]
        c = cnt[:-2, 1:-1] + cnt[2:, 1:-1] + cnt[1:-1, :-2] + cnt[1:-1, 2:]
        fill = bad & (c > 0)
        f[fill] = s[fill] / c[fill]
    bad = np.isnan(f)
    if bad.any():
        f[bad] = np.nanmean(f) if not bad.all() else 0.0
    return f


def _filled_polygons(filled):
    """Shapely geometry from contourpy ``FillType.OuterOffset`` output."""
    points, offsets = filled
    polys = []
    for pts, off in zip(points, offsets, strict=True):
        rings = [pts[off[k] : off[k + 1]] for k in range(len(off) - 1)]
        rings = [rg for rg in rings if len(rg) >= 4]
        if rings:
            polys.append(shapely.make_valid(shapely.Polygon(rings[0], rings[1:])))
    return shapely.union_all(polys) if polys else shapely.Polygon()
