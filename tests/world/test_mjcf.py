"""The MJCF builder (sim/world/mjcf.py): walls, robots and scene."""

from __future__ import annotations

import math
import pathlib

import mujoco
import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from shapely.geometry import Polygon

from sim.experiments.scenario import ASSETS
from sim.geometry.environment import Environment
from sim.world.colours import robot_colors
from sim.world.mjcf import (
    DEFAULT_OPTIONS,
    GROUP_ROBOTS,
    GROUP_WALLS,
    MJCFOptions,
    build,
    check_robots,
    resolved,
    wall_pieces,
)
from sim.world.raycast import cast, crosscheck
from tests.support import oracle
from tests.support.catalogue import CASES, environment
from tests.support.pinches import PINCHES, pinch_domain, pinch_points
from tests.support.strategies import environments, offices


def _compile(xml):
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    return model, data


def _geoms(model, prefix):
    out = []
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if name.startswith(prefix) and name[len(prefix) :].isdigit():
            out.append((int(name[len(prefix) :]), g))
    return [g for _, g in sorted(out)]


def _free_reach(env, pieces, res):
    """How far from A the free space that A lies in reaches, in units of margin + thickness: below 1 when
    the pieces close every path from A through the walls (an oracle independent of how they join)."""
    union = shapely.union_all(pieces)
    x0, y0, x1, y1 = env.bounds
    pad = 5 * (res.margin + res.thickness)
    free = shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad).difference(union)
    inside = env.polygon.representative_point()
    part = next(g for g in getattr(free, "geoms", [free]) if g.intersects(inside))
    pts = shapely.points(shapely.get_coordinates(part))
    return float(shapely.distance(pts, env.polygon).max()) / (res.margin + res.thickness)


def _check_walls(env, options=DEFAULT_OPTIONS):
    """Every claim of the module docstring about the walls, for one environment."""
    model, data = _compile(build(env, options=options))
    res = resolved(env, options)
    diam = env.diameter
    faces = _geoms(model, "face")
    walls = _geoms(model, "wall")
    assert len(faces) == (len(env.edges) if options.ray_surface == "plane" else 0)
    # the faces reproduce the edges in float64: end points within a few ulps of diam(A)
    for k, g in enumerate(faces):
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE
        assert model.geom_group[g] == GROUP_WALLS
        assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
        c, mat, half = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), model.geom_size[g][0]
        a, b = env.edges[k]
        ends = np.array([c + half * mat[:, 0], c - half * mat[:, 0]])[:, :2]
        err = min(np.abs(ends - [b, a]).max(), np.abs(ends - [a, b]).max())
        assert err <= 1e-14 * diam, (k, err)
        # the normal (local z) points into A: to the left of a → b
        d = (b - a) / np.linalg.norm(b - a)
        assert mat[:, 2] @ np.array([-d[1], d[0], 0.0]) == pytest.approx(1.0, abs=1e-15)
    # wall pieces: boxes (float64 primitives), outside A by the margin, at most two per edge
    for g in walls:
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        assert model.geom_group[g] == GROUP_WALLS
    pieces = [Polygon(p) for p in wall_pieces(env, options)]
    assert len(pieces) == len(walls) <= 2 * len(env.edges)
    # the compiled boxes are the pieces: centres in float64 to a few ulps of the map's extent
    scale = diam + np.abs(env.vertices).max()
    for g, p in zip(walls, pieces, strict=True):
        c = p.centroid
        assert np.abs(data.geom_xpos[g][:2] - [c.x, c.y]).max() <= 1e-13 * scale
    for p in pieces:
        assert p.is_valid and p.area > 0
        # slack: 1e-6 of the margin for the corners computed from centres and half sizes, and 1e-14 of
        # the coordinates for the round-off of the map's own position (a map far from the origin)
        assert p.distance(env.polygon) >= res.margin * (1 - 1e-6) - 1e-14 * np.abs(env.vertices).max()
    # the pieces close every path from A through the walls
    assert _free_reach(env, pieces, res) < 1.0
    # behind the middle of every edge, just past the margin, there is a wall (unless that point is
    # within the margin of A: behind an edge shorter than the margin, as a jog of an ulp, it can be)
    union = shapely.union_all(pieces)
    for a, b in env.edges:
        d = (b - a) / np.linalg.norm(b - a)
        q = shapely.Point(0.5 * (a + b) + res.margin * 1.01 * np.array([d[1], -d[0]]))
        if env.polygon.distance(q) >= res.margin:
            assert union.distance(q) <= 1e-12 * scale
    assert model.geom_size.dtype == np.float64
    return model


@pytest.mark.parametrize("case", CASES, ids=str)
def test_catalogue_environment_compiles_with_exact_faces_and_convex_walls(case):
    _check_walls(case.env)


@pytest.mark.parametrize("name", sorted(p.name for p in (ASSETS / "environments").glob("*.json")))
def test_bundled_environment_walls_are_closed(name):
    """The bundled maps and the held-out office: rooms behind walls thinner than the wall band."""
    _check_walls(Environment.from_file(ASSETS / "environments" / name))


def test_held_out_office_walls_are_closed():
    _check_walls(Environment.from_file(pathlib.Path(__file__).parents[1] / "data" / "held-out-office.json"))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(environments(holes=True))
def test_random_polygons_with_holes_compile(env):
    _check_walls(env)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(offices())
def test_random_offices_with_thin_walls_compile_closed(env):
    """Rooms behind walls thinner than the band: 15 of 60 such offices were open before the join fix."""
    _check_walls(env)


def test_thin_hole_is_filled_and_spike_walls_stay_outside():
    # a needle-like triangular hole (tip angle ~5°) thinner than two wall thicknesses, next to a
    # sharp reflex tip: the band swallows the hole and no piece crosses into A
    env = Environment([(0, 0), (4, 0), (4, 3), (0, 3)], holes=[[(1, 1), (3, 1.05), (1, 1.1)]], name="needle")
    _check_walls(env, MJCFOptions(wall_thickness=0.2))


def test_mesh_surface_mode_puts_pieces_on_the_edges():
    env = environment("L")
    model = _check_walls(env, MJCFOptions(ray_surface="mesh"))
    assert not _geoms(model, "face")
    pieces = shapely.union_all([Polygon(p) for p in wall_pieces(env, MJCFOptions(ray_surface="mesh"))])
    # margin 0: the pieces touch every edge of A along its whole length
    for a, b in env.edges:
        seg = shapely.LineString([a, b])
        assert seg.difference(pieces.buffer(1e-12)).length <= 1e-12


def test_robots_bodies_joints_actuators_sites():
    env = environment("L")
    x = [(0.25, 0.25), (0.25, 1.25), (0.75, 0.25)]
    r = [0.3, 0.5, math.inf]
    opt = MJCFOptions(kv=123.0)
    model, data = _compile(build(env, x, r, options=opt))
    res = resolved(env, opt, x)
    assert model.nq == model.nv == model.nu == 6
    np.testing.assert_array_equal(data.qpos.reshape(3, 2), x)  # the keyframe "initial"
    for i in range(3):
        body = model.body(f"robot{i}")
        jx, jy = model.joint(f"robot{i}_x"), model.joint(f"robot{i}_y")
        assert jx.type[0] == jy.type[0] == mujoco.mjtJoint.mjJNT_SLIDE
        np.testing.assert_array_equal(jx.axis, [1, 0, 0])
        np.testing.assert_array_equal(jy.axis, [0, 1, 0])
        geom = model.geom(f"robot{i}")
        assert geom.bodyid[0] == body.id and geom.group[0] == GROUP_ROBOTS
        assert geom.size[0] == res.robot_radius
        site = data.site(f"robot{i}_sensor")
        np.testing.assert_allclose(site.xpos, [*x[i], res.sensor_height], rtol=0, atol=1e-15)
        for axis, joint in zip("xy", (jx, jy), strict=True):
            act = model.actuator(f"robot{i}_v{axis}")
            assert act.trnid[0] == joint.id
            # <velocity>: force = kv (ctrl − qvel): gain kv, bias −kv · qvel
            assert act.gainprm[0] == 123.0 and act.biasprm[2] == -123.0
            assert act.ctrllimited[0] == 0
    # robot i wears colour i of the palette the videos and figures use; three robots, three colours
    rgba = np.array([model.geom(f"robot{i}").rgba for i in range(3)])
    assert len({tuple(c) for c in rgba.round(6)}) == 3
    np.testing.assert_allclose(rgba, robot_colors(3), atol=1e-7)  # rgba is stored in float32


@pytest.mark.parametrize("contact", ["point", "body"])
def test_robots_collide_with_walls_but_not_with_each_other(contact):
    env = environment("square")
    opt = MJCFOptions(contact=contact)
    x = [(1.0, 1.0), (1.0, 1.0), (1.5, 1.0)]
    res = resolved(env, opt, x)
    # two robots on top of each other, and a third pushed into the wall x = 2: a point robot's
    # probe just past ∂A (beyond the faces' margin), a body half its radius from ∂A
    model, data = _compile(build(env, x, [0.5] * 3, options=opt))
    data.qpos[4] = 2.0 + 2 * res.margin if contact == "point" else 2.0 - 0.5 * res.robot_radius
    mujoco.mj_forward(model, data)
    pairs = {tuple(sorted((data.contact.geom1[c], data.contact.geom2[c]))) for c in range(data.ncon)}
    name = "robot{}_probe" if contact == "point" else "robot{}"
    robot = {model.geom(name.format(i)).id for i in range(3)}
    walls = set(_geoms(model, "wall"))
    assert data.ncon >= 1
    for g1, g2 in pairs:
        assert (g1 in robot) != (g2 in robot), "robot-robot or wall-wall contact"
        assert model.geom(name.format(2)).id in (g1, g2)
        assert (g1 in walls) or (g2 in walls)
    if contact == "point":
        # the drawn body does not collide: its sphere overlaps the wall without a contact
        body = model.geom("robot2")
        assert body.contype[0] == body.conaffinity[0] == 0 and body.size[0] > 2 * res.margin


@pytest.mark.parametrize(("friction", "condim"), [(0.0, 1), (0.7, 3)])
def test_contact_parameters_reach_the_model(friction, condim):
    env = environment("square")
    opt = MJCFOptions(friction=friction, contact_timeconst=0.02, contact_dampratio=0.8, contact_width=0.004)
    model, _ = _compile(build(env, [(1.0, 1.0)], [0.5], options=opt))
    for g in [model.geom("robot0_probe").id, *_geoms(model, "wall")]:
        assert model.geom_condim[g] == condim
        assert model.geom_friction[g][0] == friction
        np.testing.assert_array_equal(model.geom_solref[g], [0.02, 0.8])
        assert model.geom_solimp[g][2] == 0.004


def test_scene_camera_frames_A_and_framebuffer_fits_720p():
    for name in ("L", "comb", "holes"):
        env = environment(name)
        model, data = _compile(build(env))
        assert model.vis.global_.offwidth >= 1280 and model.vis.global_.offheight >= 720
        assert model.light_castshadow.sum() == 0
        assert model.geom("floor").type[0] == mujoco.mjtGeom.mjGEOM_PLANE
        cam = model.camera("top").id
        pos, mat = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)
        np.testing.assert_allclose(mat[:, 2], [0, 0, 1], atol=1e-12)  # looks straight down (−z)
        # project every vertex of A (at the floor) into a 16:9 image of fovy degrees: all inside
        fovy = math.radians(model.cam_fovy[cam])
        for v in env.vertices:
            rel = np.array([*v, 0.0]) - pos
            depth = -rel @ mat[:, 2]
            ty = (rel @ mat[:, 1]) / depth / math.tan(fovy / 2)
            tx = (rel @ mat[:, 0]) / depth / math.tan(fovy / 2) / (16 / 9)
            assert abs(tx) < 1 and abs(ty) < 1


def test_document_is_standalone(tmp_path):
    # what `python -m mujoco.viewer --mjcf FILE` does: load the file on its own (walls are primitives)
    env = environment("holes")
    path = tmp_path / "world.xml"
    path.write_text(build(env, [(0.5, 0.5)], [1.0]))
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nmesh == 0 and len(_geoms(model, "wall")) >= len(env.edges) and model.nu == 2


def test_bad_robots_are_rejected_with_their_index():
    env = environment("square")
    res = resolved(env)
    with pytest.raises(ValueError, match=r"robot 1: position \[2.5, 1.0\] is outside the environment"):
        check_robots(env, [(1, 1), (2.5, 1.0)], [0.5, 0.5])
    with pytest.raises(ValueError, match=r"robot 0: position \[2.01, 1.0\] is inside a wall"):
        check_robots(env, [(2.01, 1.0)], [0.5])
    body = MJCFOptions(contact="body", robot_radius=res.robot_radius)
    with pytest.raises(ValueError, match=r"robot 2: .* closer than its body radius"):
        check_robots(env, [(1, 1), (1.5, 1.5), (1.0, 0.5 * res.robot_radius)], [0.5] * 3, body)
    # a point robot, or a body of the default radius, fits the same start
    check_robots(env, [(1, 1), (1.5, 1.5), (1.0, 0.5 * res.robot_radius)], [0.5] * 3)
    check_robots(
        env, [(1, 1), (1.5, 1.5), (1.0, 0.5 * res.robot_radius)], [0.5] * 3, MJCFOptions(contact="body")
    )
    with pytest.raises(ValueError, match="robot 0: sensing radius must be positive"):
        build(env, [(1, 1)], [-1.0])
    with pytest.raises(ValueError, match="2 positions but 1 radii"):
        build(env, [(1, 1), (1, 1.5)], [1.0])


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"wall_height": 0.0}, "MJCFOptions.wall_height must be a positive finite number"),
        ({"wall_thickness": -1.0}, "MJCFOptions.wall_thickness"),
        ({"kv": math.nan}, "MJCFOptions.kv"),
        ({"timestep": 0}, "MJCFOptions.timestep"),
        ({"ray_surface": "box"}, "MJCFOptions.ray_surface must be one of"),
        ({"offwidth": 640}, "smaller than the 1280x720 renders"),
        ({"margin": -1e-3}, "MJCFOptions.margin"),
        ({"contact": "soft"}, "MJCFOptions.contact must be one of"),
        ({"friction": -0.1}, "MJCFOptions.friction must be a finite number >= 0"),
        ({"contact_width": 0.0}, "MJCFOptions.contact_width"),
        ({"contact_dampratio": math.inf}, "MJCFOptions.contact_dampratio"),
    ],
)
def test_options_are_checked(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        MJCFOptions(**kwargs)


def test_sensor_must_sit_below_the_wall_top():
    with pytest.raises(ValueError, match=r"sensor_height .* must be below the wall height"):
        build(environment("square"), options=MJCFOptions(wall_height=0.1, sensor_height=0.2))


@pytest.mark.parametrize("name", sorted(PINCHES))
def test_walls_are_exact_where_rings_touch(name):
    # holes touching the outer ring or each other at points (floor-plan corners): the same claims
    env = pinch_domain(name)
    model = _check_walls(env)
    res = resolved(env, DEFAULT_OPTIONS)
    # rays from points at and around each pinch leave A through the face of the edge the exact
    # oracle names, at the same distance (faces are float64: a few ulps of diam(A))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    h = res.height / 2
    for kind, p in pinch_points(env, radii=(1e-6, 0.25), directions=8):
        if kind == "at":
            continue
        th = np.linspace(-math.pi, math.pi, 181)[:-1] + 0.0123
        want, _ = oracle.first_hits(env, p, thetas=th)
        got = cast(model, data, [p[0], p[1], h], th)
        ok = want > 1e-9 * env.diameter  # rays leaving A at p itself hit no face from inside
        np.testing.assert_allclose(got[ok], want[ok], rtol=0, atol=1e-12 * env.diameter)


def _scaled(env, scale, offset):
    return Environment(env.outer * scale + offset, [h * scale + offset for h in env.holes], name=env.name)


SCALED = [(s, 0.0) for s in (1e-6, 1e-3, 1.0, 1e3, 1e6)] + [(s, 1e6) for s in (1.0, 1e3, 1e6)]


@pytest.mark.parametrize(("scale", "offset"), SCALED)
@pytest.mark.parametrize("name", ["holes", "star", "two_rooms"])
def test_maps_of_any_size_and_offset_compile_with_exact_faces(name, scale, offset):
    """Wall sizes follow diam(A) and every wall is a float64 primitive, so MuJoCo takes a map a micrometre
    or a thousand kilometres across, a million units from the origin: the walls keep their claims and
    rays meet the faces within the cross-check's tolerance (1e-6 of diam(A)).  (A map much smaller
    than its offset, 1e-3 across at 1e6, is refused by the Environment itself: its area rounds to 0.)"""
    base = pinch_domain(name) if name in PINCHES else environment(name)
    env = _scaled(base, scale, offset)
    _check_walls(env)
    report = crosscheck(env, points=6, rays=60, seed=1)
    assert report["passed"], report["worst"]
    p = np.asarray(env.polygon.representative_point().coords[0])
    model, _ = _compile(build(env, [p], [env.diameter]))
    assert model.nbody == 2 + 1  # world, the faces' body, one robot
