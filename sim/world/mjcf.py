"""The MJCF builder: the domain A extruded to walls, point robots on slide joints, and a scene.

Wall geometry and its precision
-------------------------------
MuJoCo stores mesh vertices in float32, whereas primitive geoms keep float64
positions, frames and sizes; and the boxes that stop the robots do not follow
∂A at its vertices (their ends are cut square).  So the walls are two layers,
both in geom group 1:

* **Ray faces** (``ray_surface="plane"``, the default): one finite ``plane``
  geom per edge of ∂A, in the static body ``wall_faces``.  Its rectangle is
  exactly the edge (centre, half-length and frame in float64) extruded to the
  wall height, its normal points into A, and it has zero thickness, so it
  pokes into A nowhere, at any vertex.  MuJoCo's plane ray test is one-sided
  and bounded by the rectangle, so a ray from inside A meets the face of the
  edge it leaves A through, at float64 accuracy: the measured cross-check
  error is a few 1e-16 · diam(A) (see ``sim.world.raycast.crosscheck``).  Faces do
  not collide (``contype = conaffinity = 0``).  They sit in a body of their
  own because MuJoCo keeps planes out of a body's bounding volume, and
  ``mj_multiRay`` would otherwise skip them whenever a ray misses the bounding
  sphere of the body's other geoms.
* **Wall pieces**: one box per edge (:mod:`sim.world.pieces`), the strip
  behind the edge from ``margin`` out to the wall thickness, its ends
  extended or shortened so that neighbouring boxes join without a gap at
  convex and reflex vertices, and thinned where a thin part of the
  complement would let it reach another part of A.  Robots collide with
  these boxes.  A box is a primitive (float64 position, frame and size; no
  mesh, no convex hull), so the build is O(E log E) in the number of edges and
  a map of any size or offset compiles.  The boxes stay ``margin`` (default
  1e-5 · diam(A)) behind the faces, so no ray from inside A can reach a box
  before it meets a face.

``ray_surface="mesh"`` drops the faces and puts the boxes' inner faces on
∂A (margin 0): rays then hit the boxes themselves, which stop short of ∂A at
reflex vertices, kept to measure what the faces buy.
``wall_offset`` moves faces and pieces outward; it exists to show that the
cross-check catches walls in the wrong place.

Robots and contacts
-------------------
The robots' bodies, their point probes and the robot-wall contacts are built
by :mod:`sim.world.robots` (what the walls stop, ``contact``; the default body
radius).  Every length of a contact and of the collision and solver
tolerances is relative to diam(A) and every time is in seconds, so a map in
any length unit behaves the same: scaled by a power of two, a run is
bit-identical.

Names (looked up by the world, the ray caster and the renderer): bodies
``robot{i}``, joints ``robot{i}_x`` / ``robot{i}_y``, actuators
``robot{i}_vx`` / ``robot{i}_vy``, sites ``robot{i}_sensor``, geoms
``robot{i}`` (and ``robot{i}_probe`` for a point robot), ``face{k}`` (edge k of
``Environment.edges``), ``wall{p}``,
``floor``; camera ``top``; keyframe ``initial``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from sim.errors import InvalidParameter, InvalidRobots
from sim.geometry import Environment
from sim.io import held_signals
from sim.world.colours import robot_colors
from sim.world.pieces import Boxes, edge_boxes
from sim.world.robots import (
    BODY_CLEARANCE,
    BODY_FRACTION,
    CONTACTS,
    GROUP_ROBOTS,
    IMPEDANCE_WIDTH,
    POINT_PROBE,
    contact_attributes,
    default_body_radius,
    robot_lines,
    xml_number,
    xml_numbers,
)

__all__ = [
    "BODY_CLEARANCE",
    "BODY_FRACTION",
    "CONTACTS",
    "DEFAULT_OPTIONS",
    "GROUP_FACES",
    "GROUP_ROBOTS",
    "GROUP_WALLS",
    "POINT_PROBE",
    "MJCFOptions",
    "build",
    "check_robots",
    "default_body_radius",
    "load_mujoco",
    "resolved",
    "wall_pieces",
]

GROUP_WALLS = 1
"""Geom group of the walls (faces and pieces); ray casts see this group only."""
GROUP_FACES = GROUP_WALLS
CCD_TOLERANCE = 1e-6
"""Times diam(A): the convex collision's tolerance (MuJoCo's ccd_tolerance, 1e-6 for a map of diameter 1)."""

SOLVER_TOLERANCE = 1e-8
"""Times diam(A)²: the constraint solver's tolerance (MuJoCo's 1e-8 for a map of diameter 1).  The
solver compares it with a cost in (length/s²)² per unit mass, so a fixed value would stop the
iterations at a different relative precision on every scale."""

# contype/conaffinity bits: a robot (type 2, affinity 1) touches a wall (type 1, affinity 2) because
# 2 & 2 != 0, but never another robot (2 & 1 == 0 both ways).
_WALL_CONTYPE, _WALL_CONAFFINITY = 1, 2

_RAY_SURFACES = ("plane", "mesh")


def load_mujoco():
    """``import mujoco``, with the stop signals held (:func:`sim.io.held_signals`).

    MuJoCo's extension runs Python while it starts; a SIGINT or SIGTERM handled in there
    makes the import fail ("ImportError: initialization failed", a traceback and exit 1),
    or vanishes inside it, and the run goes on.  Held, the signal stops the command as soon
    as the import is done.  Later imports are the cached module and cost nothing.
    """
    with held_signals():
        import mujoco  # lazy: importing sim.world (scenario checks, sim.viz) must not load MuJoCo
    if mujoco.get_mju_user_warning() is None:
        # MuJoCo's own handler prints each warning and appends it to MUJOCO_LOG.TXT in the working
        # directory; the world reports them from MjData.warning (metrics, errors), so keep them quiet
        mujoco.set_mju_user_warning(_quiet)
    return mujoco


def _quiet(message: str) -> None:
    """A MuJoCo warning handler that drops the message (the world reads MjData.warning instead)."""


@dataclass(frozen=True)
class MJCFOptions:
    """Options of :func:`build`; ``None`` lengths scale with diam(A).

    Attributes
    ----------
    wall_height : float or None
        Height of the walls; default 0.05 · diam(A).
    wall_thickness : float or None
        Thickness of the wall pieces; default 0.02 · diam(A).
    robot_radius : float or None
        Radius of a robot's body sphere; default :data:`BODY_FRACTION` · diam(A),
        lowered to fit the starts (:func:`default_body_radius`).
    robot_mass : float
        Mass of a robot body (kg).
    kv : float
        Velocity-actuator gain (N·s/m): force = kv (u − v).  The time constant of
        velocity tracking is robot_mass / kv.
    timestep : float
        Physics timestep (s).  ``sim.world.loop.World`` overrides it with its ``sim_dt``.
    sensor_height : float or None
        Height of each robot's sensor site (the ray origin); default half the wall height.
    margin : float or None
        Gap between the ray faces and the wall pieces; default 1e-5 · diam(A).
        Ignored (0) for ``ray_surface="mesh"``.
    ray_surface : {"plane", "mesh"}
        What rays hit: exact float64 planes on ∂A, or the float32 meshes themselves.
    wall_offset : float
        Distance by which faces and pieces are moved outward from ∂A (inward if
        negative).  Only for fault-injection tests; 0 is the correct placement.
    contact_timeconst : float or None
        ``solref`` time constant of robot-wall contacts (s); default 2 · timestep
        (MuJoCo's stability floor).
    contact : {"point", "body"}
        What the walls stop: the robot's centre (it reaches ∂A; the default) or
        its body sphere (see the module notes).
    friction : float
        Sliding friction coefficient of robot-wall contacts, >= 0; 0 (the
        default) is frictionless, the projection of eqs. (30-31).
    contact_dampratio : float
        ``solref`` damping ratio of robot-wall contacts (1: critical).
    contact_width : float or None
        Penetration over which a contact stiffens (MuJoCo's ``solimp`` width);
        default :data:`IMPEDANCE_WIDTH` · diam(A).
    offwidth, offheight : int
        Offscreen framebuffer size; large enough for 1280x720 renders.
    fovy : float
        Vertical field of view of the top-down camera (degrees).

    Examples
    --------
    >>> MJCFOptions(wall_height=0.1).kv
    200.0
    >>> MJCFOptions(kv=-1.0)
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: MJCFOptions.kv must be a positive finite number, got -1.0
    """

    wall_height: float | None = None
    wall_thickness: float | None = None
    robot_radius: float | None = None
    robot_mass: float = 1.0
    kv: float = 200.0
    timestep: float = 0.005
    sensor_height: float | None = None
    margin: float | None = None
    ray_surface: str = "plane"
    wall_offset: float = 0.0
    contact_timeconst: float | None = None
    offwidth: int = 1920
    offheight: int = 1080
    fovy: float = 45.0
    contact: str = "point"
    friction: float = 0.0
    contact_dampratio: float = 1.0
    contact_width: float | None = None

    def __post_init__(self):
        optional = ("wall_height", "wall_thickness", "robot_radius", "sensor_height", "contact_timeconst")
        for name in (*optional, "contact_width"):
            _check_positive(f"MJCFOptions.{name}", getattr(self, name), optional=True)
        for name in ("robot_mass", "kv", "timestep", "fovy", "contact_dampratio"):
            _check_positive(f"MJCFOptions.{name}", getattr(self, name))
        if self.contact not in CONTACTS:
            raise InvalidParameter(f"MJCFOptions.contact must be one of {CONTACTS}, got {self.contact!r}")
        f = self.friction
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not (math.isfinite(f) and f >= 0):
            raise InvalidParameter(f"MJCFOptions.friction must be a finite number >= 0, got {f!r}")
        if self.margin is not None and not (math.isfinite(self.margin) and self.margin >= 0):
            raise InvalidParameter(f"MJCFOptions.margin must be a finite number >= 0, got {self.margin!r}")
        if not (isinstance(self.wall_offset, (int, float)) and math.isfinite(self.wall_offset)):
            raise InvalidParameter(
                f"MJCFOptions.wall_offset must be a finite number, got {self.wall_offset!r}"
            )
        if self.ray_surface not in _RAY_SURFACES:
            raise InvalidParameter(
                f"MJCFOptions.ray_surface must be one of {_RAY_SURFACES}, got {self.ray_surface!r}"
            )
        if not (0 < self.fovy < 180):
            raise InvalidParameter(f"MJCFOptions.fovy must be in (0, 180) degrees, got {self.fovy!r}")
        for name in ("offwidth", "offheight"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise InvalidParameter(f"MJCFOptions.{name} must be a positive integer, got {v!r}")
        if self.offwidth < 1280 or self.offheight < 720:
            raise InvalidParameter(
                f"MJCFOptions offwidth x offheight = {self.offwidth}x{self.offheight} is smaller than "
                "the 1280x720 renders"
            )


def _check_positive(name, value, optional=False):
    if value is None and optional:
        return
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not (math.isfinite(value) and value > 0)
    ):
        raise InvalidParameter(f"{name} must be a positive finite number, got {value!r}")


DEFAULT_OPTIONS = MJCFOptions()
"""The default :class:`MJCFOptions` (a frozen instance, safe to share)."""


@dataclass(frozen=True)
class _Resolved:
    height: float
    thickness: float
    robot_radius: float
    sensor_height: float
    margin: float
    offset: float
    timeconst: float
    width: float = 0.0
    probe: float = 0.0


def resolved(env: Environment, options: MJCFOptions = DEFAULT_OPTIONS, positions=()) -> _Resolved:
    """The options with every ``None`` length replaced by its diam(A)-relative default.

    ``positions`` are the starts the default body radius must fit
    (:func:`default_body_radius`).

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> r = resolved(env)
    >>> round(r.thickness / env.diameter, 6), r.sensor_height == r.height / 2
    (0.02, True)
    """
    diam = env.diameter
    height = options.wall_height if options.wall_height is not None else 0.05 * diam
    thickness = options.wall_thickness if options.wall_thickness is not None else 0.02 * diam
    robot_radius = options.robot_radius
    if robot_radius is None:
        robot_radius = default_body_radius(env, positions)
    sensor = options.sensor_height if options.sensor_height is not None else 0.5 * height
    if not sensor < height:
        raise InvalidParameter(f"MJCFOptions.sensor_height {sensor} must be below the wall height {height}")
    if options.ray_surface == "mesh":
        margin = 0.0
    else:
        margin = options.margin if options.margin is not None else 1e-5 * diam
    timeconst = options.contact_timeconst if options.contact_timeconst is not None else 2.0 * options.timestep
    width = options.contact_width if options.contact_width is not None else IMPEDANCE_WIDTH * diam
    return _Resolved(
        height,
        thickness,
        robot_radius,
        sensor,
        margin,
        float(options.wall_offset),
        timeconst,
        width,
        POINT_PROBE * diam,
    )


# -- robots ---------------------------------------------------------------------------------------


def check_robots(env: Environment, positions, radii, options: MJCFOptions = DEFAULT_OPTIONS):
    """Check that every robot starts in A, clear of the walls; return positions and radii as arrays.

    A robot is rejected, with a message naming it, when its position is not
    finite or lies outside A (inside a wall when within the wall thickness of
    ∂A).  With ``contact = "body"`` a robot whose body sphere would start
    inside a wall (closer to ∂A than ``robot_radius``) is rejected too; the
    default body radius fits every start (:func:`default_body_radius`), and a
    point robot may start anywhere in A, ∂A included.

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> check_robots(env, [(0.5, 0.5), (1.01, 0.5)], [0.3, 0.3])
    Traceback (most recent call last):
    ...
    sim.errors.InvalidRobots: robot 1: position [1.01, 0.5] is inside a wall (outside A by 0.01; walls are 0.0283 thick)
    >>> x, r = check_robots(env, [(0.5, 0.5), (1.0, 0.5)], [0.3, 0.3])  # a point robot on ∂A
    """
    x = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if x.size == 0 and r.size == 0:
        return x.reshape(0, 2), r
    if x.ndim != 2 or x.shape[1] != 2:
        raise InvalidRobots(f"positions must have shape (n, 2), got {x.shape}")
    if len(r) != len(x):
        raise InvalidRobots(f"{len(x)} positions but {len(r)} radii")
    walls = resolved(env, options)
    for i, (p, ri) in enumerate(zip(x, r, strict=True)):
        if not np.isfinite(p).all():
            raise InvalidRobots(f"robot {i}: position {p.tolist()} is not finite")
        if not ri > 0:
            raise InvalidRobots(f"robot {i}: sensing radius must be positive, got {ri}")
        if not env.contains(p):
            d = env.boundary_distance(p)
            if d <= walls.margin + walls.offset + walls.thickness:
                raise InvalidRobots(
                    f"robot {i}: position {p.tolist()} is inside a wall "
                    f"(outside A by {d:.3g}; walls are {walls.thickness:.3g} thick)"
                )
            raise InvalidRobots(f"robot {i}: position {p.tolist()} is outside the environment {env.name!r}")
    if options.contact == "body":
        rho = resolved(env, options, x).robot_radius
        for i, p in enumerate(x):
            d = env.boundary_distance(p)
            if d < rho:
                raise InvalidRobots(
                    f"robot {i}: position {p.tolist()} is {d:.3g} from a wall, closer than its body "
                    f'radius {rho:.3g}, so its body starts inside the wall (with contact = "body"; '
                    f'a point robot, contact = "point", may start anywhere in A)'
                )
    return x, r


# -- walls ----------------------------------------------------------------------------------------


def _boxes(env: Environment, options: MJCFOptions) -> tuple[np.ndarray, Boxes]:
    """The map's centre and the wall boxes in coordinates centred on it (so that far-offset maps keep
    the precision of their size)."""
    res = resolved(env, options)
    xmin, ymin, xmax, ymax = env.bounds
    centre = np.array([0.5 * (xmin + xmax), 0.5 * (ymin + ymax)])
    rings = [np.asarray(r, dtype=float) - centre for r in env.rings]
    # the open tip of a sharp spike of the complement stays below half the body radius: no body enters it
    return centre, edge_boxes(rings, res.margin + res.offset, res.thickness, 0.5 * res.robot_radius)


def wall_pieces(env: Environment, options: MJCFOptions = DEFAULT_OPTIONS) -> list[np.ndarray]:
    """The wall pieces (2-D rectangles, ccw), one per edge of ∂A (:mod:`sim.world.pieces`).

    Each keeps ``margin`` away from A; together they close every path from A
    through the walls.

    Examples
    --------
    >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> from shapely.geometry import Polygon
    >>> pieces = wall_pieces(env)
    >>> len(pieces), all(Polygon(p).is_valid for p in pieces)
    (4, True)
    """
    centre, boxes = _boxes(env, options)
    return list(boxes.corners() + centre)


def _faces(env: Environment, res: _Resolved):
    """One plane per edge: (centre (3,), x axis (3,), y axis (3,), half-length) with the normal into A."""
    out = []
    for a, b in env.edges:
        d = b - a
        length = math.hypot(d[0], d[1])
        u = d / length
        outward = np.array([u[1], -u[0]])
        c = 0.5 * (a + b) + res.offset * outward
        # local x along the edge, local y straight down: local z = x × y is the inward normal
        out.append(((c[0], c[1], 0.5 * res.height), (u[0], u[1], 0.0), (0.0, 0.0, -1.0), 0.5 * length))
    return out


_f, _v = xml_number, xml_numbers


def build(env: Environment, positions=(), radii=(), *, options: MJCFOptions = DEFAULT_OPTIONS) -> str:
    """The MJCF document (a self-contained string) for environment ``env`` with robots at ``positions``.

    Parameters
    ----------
    env : Environment
    positions : array_like, shape (n, 2)
        Initial robot positions (stored in the keyframe ``initial``); may be empty.
    radii : array_like, shape (n,)
        Sensing radii r_i (``inf`` allowed); robot i is coloured ``robot_colors(n)[i]``.
    options : MJCFOptions

    Returns
    -------
    str
        An MJCF document (walls are primitives, no assets but materials); it compiles with
        ``mujoco.MjModel.from_xml_string`` and opens in ``python -m mujoco.viewer``.

    Examples
    --------
    >>> import mujoco
    >>> env = Environment([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)], name="notch")
    >>> xml = build(env, [(0.5, 0.5), (1.5, 0.4)], [0.6, 0.8])
    >>> model = mujoco.MjModel.from_xml_string(xml)
    >>> model.nu, model.nq, model.body("robot1").id > 0
    (4, 4, True)
    """
    x, r = check_robots(env, positions, radii, options)
    res = resolved(env, options, x)
    colours = robot_colors(len(r))
    xmin, ymin, xmax, ymax = env.bounds
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    pad = res.margin + abs(res.offset) + res.thickness
    half_w, half_h = 0.5 * (xmax - xmin) + pad, 0.5 * (ymax - ymin) + pad
    aspect = 16 / 9
    tan_half = math.tan(math.radians(options.fovy) / 2)
    cam_z = 1.08 * max(half_h, half_w / aspect) / tan_half + res.height
    diam = env.diameter
    wall_rgba = "0.42 0.43 0.47 1"
    contact = contact_attributes(res.timeconst, options.contact_dampratio, res.width, options.friction)

    lines = [
        f"<mujoco model={quoteattr('viscov-' + env.name)}>",
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{_f(options.timestep)}" integrator="implicitfast" gravity="0 0 -9.81" '
        f'ccd_tolerance="{_f(CCD_TOLERANCE * diam)}" tolerance="{_f(SOLVER_TOLERANCE * diam * diam)}"/>',
        f'  <statistic center="{_v((cx, cy, 0))}" extent="{_f(diam)}"/>',
        "  <visual>",
        f'    <global offwidth="{options.offwidth}" offheight="{options.offheight}"/>',
        '    <quality shadowsize="0"/>',
        f'    <map znear="0.001" zfar="{_f(max(50.0, 20 * cam_z / diam))}"/>',
        '    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0 0 0"/>',
        "  </visual>",
        "  <asset>",
        '    <material name="floor" rgba="0.93 0.93 0.9 1" reflectance="0" specular="0"/>',
        f'    <material name="wall" rgba="{wall_rgba}" reflectance="0" specular="0.1"/>',
    ]
    height = res.height
    lines += ["  </asset>", "  <worldbody>"]
    floor_half = (half_w + res.thickness, half_h + res.thickness)
    lines += [
        f'    <light name="sun" pos="{_v((cx, cy, cam_z))}" dir="0 0 -1" directional="true" '
        'castshadow="false" diffuse="0.6 0.6 0.6"/>',
        f'    <camera name="top" pos="{_v((cx, cy, cam_z))}" xyaxes="1 0 0 0 1 0" '
        f'fovy="{_f(options.fovy)}"/>',
        f'    <geom name="floor" type="plane" pos="{_v((cx, cy, 0))}" size="{_v((*floor_half, diam / 20))}" '
        'material="floor" group="0" contype="0" conaffinity="0"/>',
    ]
    centre, boxes = _boxes(env, options)
    for p in range(len(boxes.centres)):
        c = boxes.centres[p] + centre
        u = boxes.directions[p]
        size = (boxes.half_lengths[p], boxes.half_thicknesses[p], height / 2)
        lines.append(
            f'    <geom name="wall{p}" type="box" pos="{_v((c[0], c[1], height / 2))}" '
            f'xyaxes="{_v((u[0], u[1], 0.0, -u[1], u[0], 0.0))}" size="{_v(size)}" material="wall" '
            f'group="{GROUP_WALLS}" contype="{_WALL_CONTYPE}" conaffinity="{_WALL_CONAFFINITY}" {contact}/>'
        )
    if options.ray_surface == "plane":
        lines.append('    <body name="wall_faces">')
        for k, (c, ax, ay, half) in enumerate(_faces(env, res)):
            lines.append(
                f'      <geom name="face{k}" type="plane" pos="{_v(c)}" xyaxes="{_v((*ax, *ay))}" '
                f'size="{_f(half)} {_f(height / 2)} {_f(height / 2)}" material="wall" group="{GROUP_FACES}" '
                'contype="0" conaffinity="0"/>'
            )
        lines.append("    </body>")
    lines += robot_lines(
        x,
        colours,
        radius=res.robot_radius,
        probe=res.probe,
        sensor_height=res.sensor_height,
        mass=options.robot_mass,
        point=options.contact == "point",
        contact=contact,
    )
    lines.append("  </worldbody>")
    if len(x):
        lines.append("  <actuator>")
        for i in range(len(x)):
            for axis in "xy":
                lines.append(
                    f'    <velocity name="robot{i}_v{axis}" joint="robot{i}_{axis}" kv="{_f(options.kv)}"/>'
                )
        lines += [
            "  </actuator>",
            "  <keyframe>",
            f'    <key name="initial" qpos="{_v(x)}"/>',
            "  </keyframe>",
        ]
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"
