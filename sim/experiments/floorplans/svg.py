"""SVG drawings: paths, polygons, polylines, rects and lines, flattened and turned into a domain.

Read: ``path`` (M, L, H, V, Z and the curves C, S, Q, T, A, absolute and relative), ``polygon``,
``polyline``, ``rect`` and ``line``, with the ``transform`` of every element and enclosing group
(matrix, translate, scale, rotate, skewX, skewY).  Curves become chords within the tolerance
(in user units of the root, after transforms).  Closed subpaths are rings; open ones and lines are
lines, an end closer than the tolerance to another line joined to it.  The free region is one face
of that linework (:func:`~sim.experiments.floorplans.plan.drawn_faces`): the one holding the seed,
or the largest.

World coordinates: SVG's y axis points down, the world's up.  With a root ``viewBox``
(x0, y0, w, h), a point (x, y) of the root's user space goes to ``scale · (x − x0, y0 + h − y)``:
the viewBox's lower-left corner is the world origin.  Without one, to ``scale · (x, H − y)`` with
H the root's ``height`` in user units (0 if absent or not a plain number).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from sim.errors import InvalidEnvironment
from sim.experiments.floorplans.plan import (
    DEFAULT_OPTIONS,
    Plan,
    PlanOptions,
    choose_component,
    default_name,
    drawn_faces,
    environment_of,
)

__all__ = ["parse_path", "parse_transform", "read_svg"]

RELATIVE_TOLERANCE = 1e-3
"""Default tolerance, times the root viewBox's diagonal (or the drawing's, without a viewBox)."""

_NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_TOKEN = re.compile(r"[MmLlHhVvZzCcSsQqTtAa]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "Z": 0, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7}


def parse_transform(text: str | None) -> np.ndarray:
    """The 3x3 matrix of an SVG ``transform`` attribute.

    Examples
    --------
    >>> parse_transform("translate(10, 5) scale(2)") @ [1.0, 1.0, 1.0]
    array([12.,  7.,  1.])
    """
    m = np.eye(3)
    if not text:
        return m
    for name, args in re.findall(r"(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)", text):
        v = [float(a) for a in _NUM.findall(args)]
        t = np.eye(3)
        if name == "matrix" and len(v) == 6:
            t[:2] = [[v[0], v[2], v[4]], [v[1], v[3], v[5]]]
        elif name == "translate" and v:
            t[0, 2], t[1, 2] = v[0], v[1] if len(v) > 1 else 0.0
        elif name == "scale" and v:
            t[0, 0], t[1, 1] = v[0], v[1] if len(v) > 1 else v[0]
        elif name == "rotate" and v:
            a = math.radians(v[0])
            r = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
            if len(v) == 3:
                sh, back = np.eye(3), np.eye(3)
                sh[:2, 2], back[:2, 2] = (v[1], v[2]), (-v[1], -v[2])
                r = sh @ r @ back
            t = r
        elif name == "skewX" and v:
            t[0, 1] = math.tan(math.radians(v[0]))
        elif name == "skewY" and v:
            t[1, 0] = math.tan(math.radians(v[0]))
        else:
            raise InvalidEnvironment(f"transform {name}({args}) has the wrong number of arguments")
        m = m @ t
    return m


def _bezier(ctrl, tol):
    """Points (excluding the first) of a quadratic or cubic Bézier within ``tol`` of the curve."""
    c = np.asarray(ctrl, dtype=float)
    if len(c) == 3:
        # |B''| = 2|P0 - 2P1 + P2|; a chord over a parameter step h errs by at most |B''| h² / 8
        bound = 0.25 * np.linalg.norm(c[0] - 2 * c[1] + c[2])
    else:
        bound = 0.75 * max(np.linalg.norm(c[0] - 2 * c[1] + c[2]), np.linalg.norm(c[1] - 2 * c[2] + c[3]))
    n = max(1, math.ceil(math.sqrt(bound / tol))) if bound > 0 else 1
    t = np.linspace(0.0, 1.0, n + 1)[1:, None]
    if len(c) == 3:
        return (1 - t) ** 2 * c[0] + 2 * (1 - t) * t * c[1] + t**2 * c[2]
    return (1 - t) ** 3 * c[0] + 3 * (1 - t) ** 2 * t * c[1] + 3 * (1 - t) * t**2 * c[2] + t**3 * c[3]


def _arc(p0, rx, ry, phi, large, sweep, p1, tol):
    """Points (excluding the first) of an SVG elliptical arc (endpoint form, SVG 1.1 F.6.5)."""
    if rx == 0 or ry == 0 or np.array_equal(p0, p1):
        return np.array([p1])
    rx, ry = abs(rx), abs(ry)
    cp, sp = math.cos(math.radians(phi)), math.sin(math.radians(phi))
    dx, dy = (p0[0] - p1[0]) / 2, (p0[1] - p1[1]) / 2
    x1, y1 = cp * dx + sp * dy, -sp * dx + cp * dy
    lam = (x1 / rx) ** 2 + (y1 / ry) ** 2
    if lam > 1:
        rx, ry = rx * math.sqrt(lam), ry * math.sqrt(lam)
    num = rx * rx * ry * ry - rx * rx * y1 * y1 - ry * ry * x1 * x1
    k = math.sqrt(max(0.0, num / (rx * rx * y1 * y1 + ry * ry * x1 * x1)))
    if large == sweep:
        k = -k
    cx1, cy1 = k * rx * y1 / ry, -k * ry * x1 / rx
    cx = cp * cx1 - sp * cy1 + (p0[0] + p1[0]) / 2
    cy = sp * cx1 + cp * cy1 + (p0[1] + p1[1]) / 2
    t0 = math.atan2((y1 - cy1) / ry, (x1 - cx1) / rx)
    t1 = math.atan2((-y1 - cy1) / ry, (-x1 - cx1) / rx)
    dt = t1 - t0
    if sweep and dt < 0:
        dt += 2 * math.pi
    elif not sweep and dt > 0:
        dt -= 2 * math.pi
    r = max(rx, ry)
    step = 2 * math.acos(max(-1.0, 1 - tol / r)) if tol < r else math.pi / 2
    n = max(2, math.ceil(abs(dt) / step))
    t = t0 + dt * np.linspace(0.0, 1.0, n + 1)[1:]
    x, y = rx * np.cos(t), ry * np.sin(t)
    pts = np.stack([cp * x - sp * y + cx, sp * x + cp * y + cy], axis=1)
    pts[-1] = p1
    return pts


def parse_path(d: str, tol: float) -> list[tuple[np.ndarray, bool]]:
    """The subpaths of an SVG path ``d`` as ``(points, closed)``, curves flattened within ``tol``.

    Examples
    --------
    >>> [(p.tolist(), c) for p, c in parse_path("M0 0 h 2 v 2 H 0 z m 5 5 l 1 0", 0.1)]
    [([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]], True), ([[5.0, 5.0], [6.0, 5.0]], False)]
    """
    tokens = _TOKEN.findall(d or "")
    subpaths, pts = [], []
    cur = np.zeros(2)
    start = np.zeros(2)
    last_ctrl, last_cmd, cmd = None, "", None
    i = 0

    def flush(closed):
        if len(pts) >= 2:
            ring = np.array(pts)
            if closed and np.array_equal(ring[0], ring[-1]):
                ring = ring[:-1]
            subpaths.append((ring, closed))

    while i < len(tokens):
        tok = tokens[i]
        if tok.isalpha():
            cmd = tok
            i += 1
        elif cmd is None:
            raise InvalidEnvironment(f"path data starts with a number, not a command: {d[:40]!r}")
        up = cmd.upper()
        rel = cmd.islower()
        n = _ARGS[up]
        if up == "Z":
            flush(True)
            pts, cur, last_cmd = [], start.copy(), "Z"
            continue
        args = tokens[i : i + n]
        if len(args) < n or any(a.isalpha() for a in args):
            raise InvalidEnvironment(f"path command {cmd!r} needs {n} numbers: {d[:40]!r}")
        v = [float(a) for a in args]
        i += n
        base = cur if rel else np.zeros(2)
        if up == "M":
            flush(False)
            cur = base + v
            start, pts = cur.copy(), [cur.copy()]
            cmd = "l" if rel else "L"  # further pairs are implicit line-tos
        elif up == "L":
            cur = base + v
            pts.append(cur.copy())
        elif up == "H":
            cur = np.array([v[0] + (cur[0] if rel else 0.0), cur[1]])
            pts.append(cur.copy())
        elif up == "V":
            cur = np.array([cur[0], v[0] + (cur[1] if rel else 0.0)])
            pts.append(cur.copy())
        elif up in ("C", "S", "Q", "T"):
            if up == "C":
                c1, c2, end = base + v[0:2], base + v[2:4], base + v[4:6]
            elif up == "S":
                c1 = 2 * cur - last_ctrl if last_cmd in ("C", "S") else cur.copy()
                c2, end = base + v[0:2], base + v[2:4]
            elif up == "Q":
                c1, end = base + v[0:2], base + v[2:4]
            else:
                c1 = 2 * cur - last_ctrl if last_cmd in ("Q", "T") else cur.copy()
                end = base + v[0:2]
            ctrl = [cur, c1, c2, end] if up in ("C", "S") else [cur, c1, end]
            pts.extend(_bezier(ctrl, tol))
            last_ctrl = ctrl[-2]
            cur = end
        else:  # A
            end = base + v[5:7]
            pts.extend(_arc(cur, v[0], v[1], v[2], bool(v[3]), bool(v[4]), end, tol))
            cur = end
        if not pts:
            pts = [cur.copy()]
        last_cmd = up
    flush(False)
    return subpaths


def _length(text) -> float | None:
    if text is None:
        return None
    m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(px)?\s*", text)
    return float(m.group(1)) if m else None


def _shapes(elem, ctm, tol_of, out, where):
    """Collect ``(points in root user space, closed)`` from ``elem`` and its children."""
    tag = elem.tag.rsplit("}", 1)[-1]
    m = ctm @ parse_transform(elem.get("transform"))
    if tag in ("defs", "clipPath", "mask", "symbol", "marker", "pattern", "style", "metadata", "title"):
        return
    tol = tol_of(m)
    found = []
    if tag == "path":
        found = parse_path(elem.get("d", ""), tol)
    elif tag in ("polygon", "polyline"):
        v = [float(a) for a in _NUM.findall(elem.get("points", ""))]
        if len(v) >= 4:
            found = [(np.array(v[: len(v) // 2 * 2]).reshape(-1, 2), tag == "polygon")]
    elif tag == "rect":
        x, y = _length(elem.get("x")) or 0.0, _length(elem.get("y")) or 0.0
        w, h = _length(elem.get("width")), _length(elem.get("height"))
        if not w or not h:
            raise InvalidEnvironment(f"{where}: a rect without a plain width and height")
        found = [(np.array([(x, y), (x + w, y), (x + w, y + h), (x, y + h)]), True)]
    elif tag == "line":
        a = [_length(elem.get(k)) or 0.0 for k in ("x1", "y1", "x2", "y2")]
        found = [(np.array([a[:2], a[2:]]), False)]
    for pts, closed in found:
        hom = np.column_stack([pts, np.ones(len(pts))]) @ m.T
        out.append((hom[:, :2], closed))
    for child in elem:
        _shapes(child, m, tol_of, out, where)


def read_svg(path, options: PlanOptions = DEFAULT_OPTIONS) -> Plan:
    """Import an SVG floor plan.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "room.svg"
    >>> _ = p.write_text('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 6">'
    ...     '<path d="M0 0 H10 V6 H0 Z M4 1 h2 l-1 2 z"/></svg>')
    >>> plan = read_svg(p)
    >>> plan.env.area, plan.env.bounds, plan.env.holes[0].max(axis=0).tolist()
    (58.0, (0.0, 0.0, 10.0, 6.0), [6.0, 5.0])
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise InvalidEnvironment(f"{path}: cannot read SVG file ({exc})") from None
    except ET.ParseError as exc:
        raise InvalidEnvironment(f"{path}: not valid XML ({exc})") from None
    if root.tag.rsplit("}", 1)[-1] != "svg":
        raise InvalidEnvironment(f"{path}: the root element is <{root.tag}>, not <svg>")
    vb = [float(a) for a in _NUM.findall(root.get("viewBox", ""))]
    if root.get("viewBox") is not None and (len(vb) != 4 or vb[2] <= 0 or vb[3] <= 0):
        raise InvalidEnvironment(f"{path}: viewBox {root.get('viewBox')!r} is not 'x y width height'")
    x0, y1 = (vb[0], vb[1] + vb[3]) if vb else (0.0, _length(root.get("height")) or 0.0)
    diag = math.hypot(vb[2], vb[3]) if vb else None
    shapes: list = []
    first: list = []
    if diag is None:
        _shapes(root, np.eye(3), lambda m: math.inf, first, str(path))
        pts = np.concatenate([p for p, _ in first]) if first else np.zeros((1, 2))
        diag = float(np.hypot(*(pts.max(0) - pts.min(0))))
    tol = RELATIVE_TOLERANCE * diag if options.tolerance is None else options.tolerance

    def tol_of(m):
        # chords are made in the element's own units, then mapped by m: divide by its largest stretch
        return tol / max(np.linalg.norm(m[:2, :2], 2), 1e-300)

    _shapes(root, np.eye(3), tol_of, shapes, str(path))
    if not shapes:
        raise InvalidEnvironment(f"{path}: no path, polygon, polyline, rect or line")

    def to_world(r):
        return options.scale * np.column_stack([r[:, 0] - x0, y1 - r[:, 1]])

    world = [to_world(p) for p, c in shapes if c and len(p) >= 3]
    lines = [to_world(p) for p, c in shapes if not c]
    faces, dangling = drawn_faces(world, lines, options.scale * tol, str(path))
    comp = choose_component(faces, options.seed, str(path), "region enclosed by the drawing's lines")
    env = environment_of(comp, default_name(path, options), options.units, str(path))
    source = {
        "format": "svg",
        "file": path.name,
        "shapes": len(shapes),
        "rings": len(world),
        "lines": len(lines),
        "dangling_lines": dangling,
        "tolerance": tol,
        "scale": options.scale,
        "y_flip": f"world = scale * (x - {x0:g}, {y1:g} - y)",
        "component": "largest" if options.seed is None else {"seed": list(options.seed)},
    }
    desc = (
        f"Imported from the SVG drawing {path.name} ({len(shapes)} shapes: {len(world)} rings and {len(lines)} "
        f"open lines; {dangling} line pieces enclose nothing; curves within {tol:.3g} user units; world = "
        f"{options.scale:g} * (x - {x0:g}, {y1:g} - y), y up): "
        + (
            "the largest region the lines enclose."
            if options.seed is None
            else f"the region the lines enclose around {list(options.seed)}."
        )
    )
    return Plan(env, source, desc)
