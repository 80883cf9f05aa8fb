"""The robots of the MJCF: bodies at their starts, point probes, robot-wall contacts, the body radius.

Each robot is a body on two slide joints.  The body stands at its start
position and each joint's reference is the start coordinate, so ``qpos0``
is the start configuration (a viewer opens on it) and ``qpos`` is the world
position x_i itself.

What the walls stop (:data:`CONTACTS`, ``MJCFOptions.contact``):

* ``"point"`` (the default): the paper's robot is a point x_i ∈ A, with ∂A
  part of A.  The walls stop a probe sphere at x_i (radius :data:`POINT_PROBE`
  · diam(A), smaller than the ray faces' margin), so x_i can reach ∂A; the
  world (:mod:`sim.world.loop`) then holds it on ∂A, where the law's own
  boundary branch (eqs. 30-31) runs.  The body sphere is drawn, and does not
  collide.
* ``"body"``: the body sphere collides, and x_i stays its radius off ∂A.

Robot-wall contacts are frictionless by default (normal contact only), so a
wall removes the normal part of a robot's velocity and keeps the tangential
part: the projection of eq. (31).  Every length of a contact (the probe, the
impedance width) is relative to diam(A), its time constant in seconds.
"""

from __future__ import annotations

import numpy as np

from sim.geometry import Environment
from sim.geometry.constants import LENGTH_TOL

__all__ = [
    "BODY_CLEARANCE",
    "BODY_FRACTION",
    "CONTACTS",
    "GROUP_PROBES",
    "GROUP_ROBOTS",
    "IMPEDANCE_WIDTH",
    "POINT_PROBE",
    "ROBOT_CONAFFINITY",
    "ROBOT_CONTYPE",
    "contact_attributes",
    "default_body_radius",
    "robot_lines",
    "xml_number",
    "xml_numbers",
]

GROUP_ROBOTS = 2
"""Geom group of the robot bodies."""
GROUP_PROBES = 3
"""Geom group of the point robots' contact probes (not drawn: MuJoCo shows groups 0-2 by default)."""

# contype/conaffinity bits: a robot (type 2, affinity 1) touches a wall (type 1, affinity 2) because
# 2 & 2 != 0, but never another robot (2 & 1 == 0 both ways).
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1

CONTACTS = ("point", "body")
"""What the walls stop: the robot's centre x_i (it reaches ∂A), or its body sphere."""

BODY_FRACTION = 0.006
"""The default body radius, times diam(A), when every start is clear of the walls by twice that."""

BODY_CLEARANCE = 0.5
"""The default body radius is at most this fraction of the smallest distance from a start to ∂A."""

POINT_PROBE = 1e-6
"""Times diam(A): the radius of a point robot's contact probe, below the ray faces' default margin
(1e-5 · diam(A)), so the probe meets the wall pieces only after x_i has reached ∂A."""

IMPEDANCE_WIDTH = 1e-3
"""Times diam(A): the default penetration over which a contact stiffens (MuJoCo's solimp width;
MuJoCo's own default, 0.001, is this for a map of diameter 1)."""


def xml_number(x) -> str:
    """A float as MJCF text; repr round-trips a float64 exactly through MuJoCo's parser."""
    return repr(float(x))


def xml_numbers(values) -> str:
    """Floats as a space-separated MJCF list (see :func:`xml_number`)."""
    return " ".join(xml_number(v) for v in np.asarray(values, dtype=float).ravel())


def default_body_radius(env: Environment, positions=()) -> float:
    """The body radius used when none is given: a fraction of diam(A) that fits every start.

    :data:`BODY_FRACTION` · diam(A), lowered to :data:`BODY_CLEARANCE` times the
    smallest distance from a start to ∂A, so that no start that lies in A is
    refused for its body (a start on ∂A itself is a point robot's start, see
    ``contact``; it does not lower the radius).  A length relative to the map.

    Examples
    --------
    >>> env = Environment([(0, 0), (12, 0), (12, 4), (0, 4)])
    >>> round(default_body_radius(env) / env.diameter, 6)
    0.006
    >>> default_body_radius(env, [(6.0, 2.0), (0.0139, 2.0)])  # half of the 0.0139 clearance
    0.00695
    """
    radius = BODY_FRACTION * env.diameter
    on_wall = LENGTH_TOL * env.diameter  # a start on a slanted wall is rounded a few ulps off it
    for p in np.asarray(positions, dtype=float).reshape(-1, 2):
        if env.contains(p):
            d = env.boundary_distance(p)
            if d > on_wall:
                radius = min(radius, BODY_CLEARANCE * d)
    return radius


def contact_attributes(timeconst: float, dampratio: float, width: float, friction: float) -> str:
    """The contact attributes every colliding geom carries (walls and robots: a contact mixes the two).

    Examples
    --------
    >>> contact_attributes(0.01, 1.0, 0.001, 0.0)
    'solref="0.01 1.0" solimp="0.9 0.95 0.001 0.5 2" condim="1" friction="0 0 0"'
    """
    if friction > 0:
        # MuJoCo's torsional and rolling coefficients, for a contact with tangential friction
        rub = f'condim="3" friction="{xml_number(friction)} 0.005 0.0001"'
    else:
        rub = 'condim="1" friction="0 0 0"'
    solref = f'solref="{xml_number(timeconst)} {xml_number(dampratio)}"'
    # MuJoCo's default impedance curve, with its width (a length) relative to the map
    return f'{solref} solimp="0.9 0.95 {xml_number(width)} 0.5 2" {rub}'


def robot_lines(
    x, colours, *, radius: float, probe: float, sensor_height: float, mass: float, point: bool, contact: str
) -> list[str]:
    """The ``<body>`` of every robot: at its start, slide joints referenced there, geoms, sensor site.

    ``radius`` is the body sphere's, ``probe`` the point probe's (used when
    ``point``), ``contact`` the attributes of :func:`contact_attributes`.
    """
    z_body = radius * 1.05
    lines = []
    for i, rgba in enumerate(colours):
        p = x[i]
        body = (
            f'      <geom name="robot{i}" type="sphere" size="{xml_number(radius)}" '
            f'mass="{xml_number(mass)}" rgba="{xml_numbers(rgba)}" group="{GROUP_ROBOTS}" '
        )
        if point:
            # the drawn body does not collide; the probe at x_i does, so x_i itself meets ∂A
            body += 'contype="0" conaffinity="0"/>'
            probe_geom = (
                f'      <geom name="robot{i}_probe" type="sphere" size="{xml_number(probe)}" mass="0" '
                f'rgba="0 0 0 0" group="{GROUP_PROBES}" contype="{ROBOT_CONTYPE}" '
                f'conaffinity="{ROBOT_CONAFFINITY}" {contact}/>'
            )
        else:
            body += f'contype="{ROBOT_CONTYPE}" conaffinity="{ROBOT_CONAFFINITY}" {contact}/>'
        lines += [
            f'    <body name="robot{i}" pos="{xml_numbers((p[0], p[1], z_body))}">',
            # the mass, given; the rotational inertia moves nothing on two slide joints, and one
            # derived from the radius falls below MuJoCo's floor (1e-15) on a map a micrometre across
            f'      <inertial pos="0 0 0" mass="{xml_number(mass)}" diaginertia="{xml_numbers((mass,) * 3)}"/>',
            f'      <joint name="robot{i}_x" type="slide" axis="1 0 0" ref="{xml_number(p[0])}"/>',
            f'      <joint name="robot{i}_y" type="slide" axis="0 1 0" ref="{xml_number(p[1])}"/>',
            body,
            *([probe_geom] if point else []),
            f'      <site name="robot{i}_sensor" pos="0 0 {xml_number(sensor_height - z_body)}" '
            f'size="{xml_number(radius / 3)}" rgba="{xml_numbers(rgba)}" group="{GROUP_ROBOTS}"/>',
            "    </body>",
        ]
    return lines
