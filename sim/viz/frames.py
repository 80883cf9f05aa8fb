"""Single frames of a recorded run: offscreen MuJoCo rendering with the overlays drawn as scene geoms.

For each frame the robots' recorded positions are written into ``qpos``,
``mj_forward`` places the bodies, ``mjv_updateScene`` fills the scene from the
model (floor, walls, robots), and the overlay hooks then append decor geoms
to the scene before ``mjr_render`` (the ``modify_scene`` pattern of
mujoco_playground's renderer):

* each robot's current cell (range-limited visibility power cell, Algorithm 1)
  filled translucent in the robot's colour: the cell's drawing polygon is
  triangulated and every triangle is one ``mjGEOM_TRIANGLE`` decor geom;
* its sensing circle ∂B(x_i, r_i) as an outline: one ``mjGEOM_MESH`` decor geom
  per robot, drawing a thin annulus mesh that is added to the model at render
  time (one draw call instead of dozens of line segments);
* its trajectory so far as a polyline of thin flat ``mjGEOM_BOX`` segments,
  simplified (Douglas-Peucker) to a fraction of a pixel;
* in a run with robot events, grey crosses on the failed robots (:mod:`sim.viz.marks`);
* then any extra hooks the caller passes (``overlays``).

After the scene, pixel hooks (``pixel_overlays``) draw into the image; the last of them is the
heads-up display (:mod:`sim.viz.hud`, ``RenderStyle.hud``): a strip under the map with the time,
H(t) as a number and a live plot, and a scale bar.  The frame's shape follows A: with
:func:`fitted_size` its aspect is that of A's bounding box (walls and margin included) plus the
strip, so no side of it is black.

Why these choices (measured on the 2-core CPU machine, Mesa llvmpipe, 1280x720,
CPU time per frame): clearing and reading the pixels back cost ~5 ms, a floor
that fills the view ~6 ms, and each scene geom ~10-30 µs (one draw call
each); a GL line costs ~3x a triangle, which is why outlines are meshes and
trails are boxes.  Multisampling is turned off (``offsamples = 0``; it costs
2.5x), and so are shadows and reflections; robot spheres are drawn with a
coarse tessellation.  MuJoCo draws a transparent geom in two passes (back and
front faces), so by default the translucent cells are blended with the floor
colour once, in Python, and drawn opaque (``RenderStyle.cell_blend``); the
pixels are the same.  The view is an orthographic top-down camera (added to
the model as ``viscov_top``) framing the environment and its walls, so one
pixel is the same length everywhere and :meth:`FrameRenderer.world_to_pixel`
is exact.  Vertical planes (the walls' ray faces) are edge-on to it and hidden.

With many robots (``RenderStyle.overlay``, from ``RASTER_MIN_ROBOTS`` on) the
overlays are drawn into the pixels instead (:mod:`sim.viz.raster`): MuJoCo renders
the floor and walls once, and each frame fills the cells, circles, trails and
robot bodies in one compiled scanline pass (1024 robots: ~10 000 geoms and
~0.4 s a frame as geoms).

MUJOCO_GL must name a working backend before mujoco is first imported;
``import sim`` picks ``egl`` unless the user chose one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from sim.errors import RenderError
from sim.geometry import cells
from sim.viz.colours import robot_colors
from sim.viz.hud import Hud
from sim.viz.marks import draw_crosses, failed, live_cell_triangles, robot_rgba
from sim.viz.plots import length_units
from sim.viz.posing import RobotPoser
from sim.viz.raster import RasterOverlays, floor_mask, region_outlines
from sim.viz.shapes import cell_triangles, ring_mesh, simplify_indices
from sim.viz.style import RASTER_MIN_ROBOTS, RenderStyle, fitted_size, strip_rows, view_of
from sim.world import build
from sim.world.mjcf import load_mujoco

__all__ = [
    "CAMERA_NAME",
    "RASTER_MIN_ROBOTS",
    "FrameRenderer",
    "Overlay",
    "PixelOverlay",
    "RenderStyle",
    "fitted_size",
    "render_frame",
]

CAMERA_NAME = "viscov_top"
"""Name of the orthographic top-down camera added to the model for rendering."""

RING_PREFIX = "viscov_ring"
"""Names of the sensing-ring meshes added to the model (one per distinct finite radius)."""

Overlay = Callable[[object, int], None]
"""A render-time hook ``overlay(scene, k)``: append decor geoms to the ``mujoco.MjvScene`` of
recording index ``k`` (from ``scene.ngeom`` on, at most up to ``scene.maxgeom``)."""

PixelOverlay = Callable[[np.ndarray, int], None]
"""A hook ``overlay(image, k)`` drawing into the rendered (H, W, 3) uint8 ``image`` of recording
index ``k``, in place.  A video frame that repeats the one before is drawn again from the same
scene image, so a hook must draw the same pixels for the same ``k``."""


def _light_gain(model) -> np.ndarray:
    """Per RGB channel, the factor by which the model's lights scale the colour of an upward-facing surface.

    The top-down camera's headlight shines straight down; directional lights
    count with the cosine of their angle to the vertical; point and spot
    lights are counted at full strength (an approximation: the overlays only
    need to look right, and the bundled models use directional light).
    """
    gain = np.array(model.vis.headlight.ambient, dtype=float) + np.array(
        model.vis.headlight.diffuse, dtype=float
    )
    for j in range(model.nlight):
        if not model.light_active[j]:
            continue
        cos = max(0.0, -float(model.light_dir[j][2]))
        gain += np.asarray(model.light_ambient[j], dtype=float) + cos * np.asarray(
            model.light_diffuse[j], dtype=float
        )
    return np.maximum(gain, 1e-3)


class FrameRenderer:
    """Renders frames of one recording; holds the GL context, so close it (or use ``with``).

    Parameters
    ----------
    recording : Recording
        Needs ``env``, ``radii`` (n,), ``times`` (T,), ``positions`` (T, n, 2).
    size : (int, int)
        Width and height in pixels.
    style : RenderStyle
    model_xml : str, optional
        The MJCF to render; by default ``sim.world.build(env, positions[0], radii)``.
    cells_fn : callable, optional
        ``cells_fn(env, positions, radii) -> list`` of objects with
        ``to_polygon(max_error)``; by default :func:`sim.geometry.cells`.
    max_geom : int
        Capacity of the scene; overlay geoms beyond it are dropped and counted
        in ``dropped_geoms``.
    overlays : sequence of Overlay
        Extra render-time hooks, called in order after the built-in overlays
        of ``style`` (cells, sensing circles, trails).
    pixel_overlays : sequence of PixelOverlay
        Hooks drawing into the rendered image, called in order before the heads-up display.

    Attributes
    ----------
    pixel : float
        Length of one pixel in world units.
    tolerance : float
        Largest distance (world units) between a drawn polygon and the exact curve.
    colors : ndarray, shape (n, 4)
        The robots' colours (:func:`sim.viz.colours.robot_colors`).
    overlays : list of Overlay
        The hooks :meth:`render` calls, built-in ones first.
    pixel_overlays : list of PixelOverlay
        The hooks :meth:`decorate` calls, the heads-up display (``hud``) last.
    hud : Hud or None
        The strip under the map (``style.hud``); the map fills the rows above ``hud.top``.
    cell_frames, dropped_geoms, last_geoms : int
        Frames whose cells were computed, overlay geoms that did not fit in
        the scene, and overlay geoms of the last frame.

    Examples
    --------
    It needs a GL context, so this example is not a doctest::

        with FrameRenderer(recording, size=(1280, 720)) as fr:
            image = fr.render(len(recording.times) - 1)  # (720, 1280, 3) uint8
    """

    def __init__(
        self,
        recording,
        *,
        size: tuple[int, int] = (1280, 720),
        style: RenderStyle | None = None,
        model_xml: str | None = None,
        cells_fn: Callable | None = None,
        max_geom: int = 20000,
        overlays: Sequence[Overlay] = (),
        pixel_overlays: Sequence[PixelOverlay] = (),
    ):
        self.recording = recording
        self.style = style or RenderStyle()
        self.size = (int(size[0]), int(size[1]))
        self.cells_fn = cells_fn or cells
        self.positions = np.asarray(recording.positions, dtype=float)
        if self.positions.ndim != 3 or self.positions.shape[2] != 2 or len(self.positions) == 0:
            raise RenderError(f"recording.positions must have shape (T, n, 2), got {self.positions.shape}")
        self.n = self.positions.shape[1]
        alive = getattr(recording, "alive", None)  # None: no robot events (or a recording-like object)
        self.alive = None if alive is None else np.asarray(alive, dtype=bool)  # marks: sim.viz.marks
        self.radii = np.asarray(recording.radii, dtype=float).reshape(-1)
        if len(self.radii) != self.n:
            raise RenderError(f"{self.n} robots in positions but {len(self.radii)} radii")
        if model_xml is None:
            model_xml = build(recording.env, self.positions[0], self.radii)
        strip = strip_rows(self.style, *self.size)
        self._center, self._extent = view_of(recording.env, self.size, self.style.margin, strip)
        self.pixel = self._extent / self.size[1]
        self._line_w = self.style.line_px * self.pixel
        self.tolerance = self.style.tolerance_px * self.pixel
        want_raster = self.alive is None and (  # the event marks are scene geoms
            self.style.overlay == "raster" or (self.style.overlay == "auto" and self.n >= RASTER_MIN_ROBOTS)
        )
        self._compile(model_xml, rings=not want_raster)
        self.light_gain = _light_gain(self.model)
        if want_raster and self._floor_colour() is None:
            want_raster = False  # the raster overlays go on a floor of one colour
            self._compile(model_xml, rings=True)
        self.raster = want_raster
        self._paint_robots()
        self._rings = [] if want_raster else self._ring_poses()
        self._cell_rgba, self.cell_blend = self._cell_colours()
        self._z = 1e-3 * max(self._extent, 1e-9)
        trail_tol = self.style.trail_tolerance_px * self.pixel
        self._trail_keep = [simplify_indices(self.positions[:, i], trail_tol) for i in range(self.n)]
        self._cell_cache: dict[int, list[np.ndarray]] = {}
        self._frame_cells = None
        self.cell_frames = 0
        self.dropped_geoms = 0
        self.last_geoms = 0
        built_in = (
            ()
            if want_raster
            else (
                (self.style.cells, self._draw_cells),
                (self.style.sensing, self._draw_sensing),
                (self.style.trails, self._draw_trails),
                (self.alive is not None, self._draw_failed),
            )
        )
        self.overlays: list[Overlay] = [hook for on, hook in built_in if on] + list(overlays)
        self.hud = (
            Hud(
                self.size,
                strip,
                pixel=self.pixel,
                times=recording.times,
                coverage=recording.coverage,
                max_coverage=recording.max_coverage,
                units=length_units(recording.env),
            )
            if strip
            else None
        )
        if self.hud is not None:
            for e in getattr(recording, "events", ()):  # a dotted line on the H plot at each robot event
                self.hud.mark_time(e.fired_at)
        self.pixel_overlays: list[PixelOverlay] = list(pixel_overlays) + ([self.hud] if self.hud else [])
        self._open_renderer(max_geom)
        self._raster = self._raster_overlays() if want_raster else None

    # -- set-up -------------------------------------------------------------------------------------

    def _compile(self, model_xml: str, rings: bool = True) -> None:
        """Compile ``model_xml`` with the top-down camera (and the ring meshes) added, render settings cut."""
        mujoco = load_mujoco()  # lazy: importing sim.viz must not load MuJoCo (or pick its GL back end)

        W, H = self.size
        spec = mujoco.MjSpec.from_string(model_xml)
        glob = spec.visual.global_
        glob.offwidth = max(int(glob.offwidth), W)
        glob.offheight = max(int(glob.offheight), H)
        quality = spec.visual.quality
        quality.offsamples = 0
        # Robot bodies are a few pixels across; MuJoCo's default sphere tessellation
        # (28 x 16) costs ~2 ms a frame for 30 of them on llvmpipe and cannot be seen.
        quality.numslices = min(int(quality.numslices), 12)
        quality.numstacks = min(int(quality.numstacks), 8)
        cam = spec.worldbody.add_camera(name=CAMERA_NAME)
        cam.pos = [float(self._center[0]), float(self._center[1]), 2.0 * self.recording.env.diameter + 1.0]
        cam.quat = [1.0, 0.0, 0.0, 0.0]
        # An orthographic camera's fovy is the view's height in length units, which the compiler
        # refuses at 180 or more (a map in millimetres, a 200 m plan): compile with a placeholder
        # and set the height on the model (the renderer reads it from there).
        cam.fovy = 1.0
        cam.proj = mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
        self._ring_of = {}
        finite = sorted({float(r) for r in self.radii if math.isfinite(r)}) if rings else []
        for j, r in enumerate(finite):
            verts, faces = ring_mesh(r, self._line_w, self.tolerance)
            spec.add_mesh(
                name=f"{RING_PREFIX}{j}", uservert=verts.ravel().tolist(), userface=faces.ravel().tolist()
            )
            self._ring_of[r] = f"{RING_PREFIX}{j}"
        self._cover_view(spec)
        try:
            self.model = spec.compile()
        except Exception as exc:
            raise RenderError(f"cannot compile the model for rendering: {exc}") from None
        self.model.cam_fovy[self.model.camera(CAMERA_NAME).id] = float(self._extent)
        self.data = mujoco.MjData(self.model)
        self.poser = RobotPoser(self.model, self.n)
        self._option = mujoco.MjvOption()
        # Sensor sites sit above the robot bodies; they would show as dots.
        self._option.sitegroup[:] = 0
        self._hide_edge_on_planes()

    def _cover_view(self, spec) -> None:
        """Stretch the plane named ``floor`` under the whole view, so no part of the frame is background."""
        floor = next((g for g in spec.geoms if g.name == "floor"), None)
        if floor is None:
            return
        half = 0.5 * self._extent * np.array([self.size[0] / self.size[1], 1.0])
        # the floor is centred on A's box; reach every corner of the view from there
        reach = np.abs(self._center - np.asarray(floor.pos[:2], dtype=float)) + half
        floor.size = [max(float(floor.size[0]), reach[0]), max(float(floor.size[1]), reach[1]), floor.size[2]]

    def _paint_robots(self) -> None:
        """Robot bodies in their colours, lit to show exactly that colour, and at least ``robot_px`` wide."""
        import mujoco  # lazy: importing sim.viz must not load MuJoCo (or pick its GL back end)

        self.colors = robot_colors(self.n)
        # MuJoCo lights an upward-facing surface by (headlight + lights) x colour;
        # dividing by that gain makes the overlays appear in exactly their colour.
        self.light_gain = _light_gain(self.model)
        self.overlay_colors = self.colors.copy()
        self.overlay_colors[:, :3] = np.clip(self.colors[:, :3] / self.light_gain, 0.0, 1.0)
        min_radius = self.style.robot_px * self.pixel
        for i in range(self.n):
            for g in self.poser.geoms_of(i):
                self.model.geom_rgba[g] = self.overlay_colors[i]
                # Only the picture changes: nothing is simulated with this model.
                if self.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
                    self.model.geom_size[g, 0] = max(self.model.geom_size[g, 0], min_radius)

    def _ring_poses(self) -> list:
        """Per robot with a finite radius: (robot, mesh id, rotation (9,), offset (3,)) of its ring."""
        import mujoco  # lazy: importing sim.viz must not load MuJoCo (or pick its GL back end)

        rings = []
        for i, r in enumerate(self.radii):
            if math.isfinite(r):
                mid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_MESH, self._ring_of[float(r)])
                rot = np.zeros(9)
                mujoco.mju_quat2Mat(rot, self.model.mesh_quat[mid])
                # The compiler moves a mesh to its inertial frame; undo that so
                # the ring is centred on the robot and lies flat.
                rings.append((i, mid, rot, rot.reshape(3, 3) @ self.model.mesh_pos[mid]))
        return rings

    def _cell_colours(self) -> tuple[np.ndarray, str]:
        """The cells' RGBA (float32, per robot) and the blend mode that gives ``cell_alpha``."""
        alpha = self.style.cell_alpha
        floor = self._floor_colour() if self.style.cell_blend == "floor" else None
        if floor is not None:
            blended = alpha * self.colors[:, :3] + (1.0 - alpha) * floor
            rgba = np.c_[np.clip(blended / self.light_gain, 0.0, 1.0), np.ones(self.n)]
        else:
            # MuJoCo draws a transparent geom twice (back-face pass, then front-face pass),
            # so a fill of opacity a shows as 1 - (1 - a)^2; ask for the root to get cell_alpha.
            rgba = np.c_[self.overlay_colors[:, :3], np.full(self.n, 1.0 - math.sqrt(1.0 - alpha))]
        return rgba.astype(np.float32), "floor" if floor is not None else "gl"

    def _open_renderer(self, max_geom: int) -> None:
        import mujoco  # lazy: importing sim.viz must not load MuJoCo (or pick its GL back end)

        W, H = self.size
        try:
            self.renderer = mujoco.Renderer(self.model, H, W, max_geom=max_geom)
        except Exception as exc:
            raise RenderError(
                f"cannot create an offscreen GL context ({exc}); is MUJOCO_GL=egl working?"
            ) from None
        scn = self.renderer.scene
        scn.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        scn.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self._mj = mujoco
        self._consts = (
            np.ones(3),
            mujoco.mjtGeom.mjGEOM_TRIANGLE,
            mujoco.mjtGeom.mjGEOM_BOX,
            mujoco.mjtGeom.mjGEOM_MESH,
        )

    def _floor_colour(self) -> np.ndarray | None:
        """The displayed RGB (0-1) of the geom named ``floor``, or ``None`` if there is none."""
        import mujoco  # lazy: importing sim.viz must not load MuJoCo (or pick its GL back end)

        g = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        if g < 0:
            return None
        mat = self.model.geom_matid[g]
        if mat >= 0 and self.model.mat_texid[mat].max() >= 0:
            return None  # a textured floor is not one colour
        rgb = self.model.mat_rgba[mat, :3] if mat >= 0 else self.model.geom_rgba[g, :3]
        return np.clip(np.asarray(rgb, dtype=float) * self.light_gain, 0.0, 1.0)

    def _hide_edge_on_planes(self) -> None:
        """Hide vertical planes (the walls' ray faces): the top-down camera sees them edge-on."""
        import mujoco  # lazy: importing sim.viz must not load MuJoCo (or pick its GL back end)

        mujoco.mj_forward(self.model, self.data)
        hidden = len(self._option.geomgroup) - 1
        for g in range(self.model.ngeom):
            if self.model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE:
                continue
            normal_z = self.data.geom_xmat[g].reshape(3, 3)[2, 2]
            if abs(normal_z) < 1e-9:
                self.model.geom_group[g] = hidden
        self._option.geomgroup[hidden] = 0

    def _raster_overlays(self) -> RasterOverlays:
        """Hide the robot bodies, render floor and walls once, and set up the raster overlays on that floor."""
        self.model.geom_group[np.isin(self.model.geom_bodyid, self.poser.bodies)] = (
            len(self._option.geomgroup) - 1
        )
        self.renderer.update_scene(self.data, camera=CAMERA_NAME, scene_option=self._option)
        self._background = self.renderer.render().copy()
        floor_rgb, s = self._floor_colour(), self.style
        return RasterOverlays(
            positions=self.positions,
            radii=self.radii,
            to_pixel=self.world_to_pixel,
            pixel=self.pixel,
            colors=self.colors[:, :3],
            cell_rgb=s.cell_alpha * self.colors[:, :3] + (1.0 - s.cell_alpha) * floor_rgb,
            widths=(s.line_px, s.tolerance_px, s.robot_px),
            trail_keep=self._trail_keep,
            floor=floor_mask(self._background, floor_rgb),
            show=(s.cells, s.sensing, s.trails),
        )

    # -- geometry ---------------------------------------------------------------

    def world_to_pixel(self, points) -> np.ndarray:
        """(column, row) pixel coordinates of world points (x, y), row 0 at the top.

        The map is affine: the centre of the environment's bounding box is the
        image centre and one pixel is ``self.pixel`` world units.

        Examples
        --------
        The constructor needs a GL context, so this example is not a doctest::

            with FrameRenderer(recording, size=(640, 360)) as fr:
                cols_rows = fr.world_to_pixel(recording.positions[0])
        """
        p = np.asarray(points, dtype=float)
        W, H = self.size
        col = W / 2 + (p[..., 0] - self._center[0]) / self.pixel
        row = H / 2 - (p[..., 1] - self._center[1]) / self.pixel
        return np.stack([col, row], axis=-1)

    def cell_triangles(self, k: int) -> list[np.ndarray]:
        """Per robot, the triangles (m, 3, 2) of its cell at recording index ``k`` (cached).

        In raster mode, the cells' outlines instead: (edges (e, 2, 2), ptr by robot), world units.
        """
        tris = self._cell_cache.get(k)
        if tris is None:
            env, x = self.recording.env, self.positions[k]
            if self.raster:
                tris = region_outlines([c.region for c in self.cells_fn(env, x, self.radii)], self.tolerance)
            elif self.alive is not None:
                tris = live_cell_triangles(self.cells_fn, env, x, self.radii, self.alive[k], self.tolerance)
            else:
                tris = cell_triangles(self.cells_fn, env, x, self.radii, self.tolerance)
            self.add_cells(k, tris)
        return tris

    def cached_cells(self, k: int) -> list[np.ndarray] | None:
        """The cell triangles of recording index ``k`` if they were computed already, else ``None``."""
        return self._cell_cache.get(k)

    def add_cells(self, k: int, tris: list[np.ndarray]) -> None:
        """Keep the cell triangles of recording index ``k`` computed elsewhere (a worker process)."""
        self._cell_cache[k] = tris
        self.cell_frames += 1

    def trail(self, i: int, k: int) -> np.ndarray:
        """Robot i's simplified trajectory from the start up to recording index ``k``."""
        keep = self._trail_keep[i]
        idx = keep[: np.searchsorted(keep, k, side="right")]
        pts = self.positions[idx, i]
        if len(idx) == 0 or idx[-1] != k:
            pts = np.concatenate([pts, self.positions[k : k + 1, i]])
        return pts

    # -- drawing ------------------------------------------------------------------

    def _draw_cells(self, scn, k: int) -> None:
        """Overlay: every robot's cell, one triangle geom per triangle of its drawing polygon."""
        mj = self._mj
        one, TRI, _, _ = self._consts
        geoms, cap, g, z = scn.geoms, scn.maxgeom, scn.ngeom, self._z
        dropped = 0
        for i, tris in enumerate(self._frame_cells):
            if len(tris) == 0:
                continue
            rgba = self._cell_rgba[i]
            a = tris[:, 1] - tris[:, 0]
            b = tris[:, 2] - tris[:, 0]
            mats = np.zeros((len(tris), 9))
            mats[:, 0], mats[:, 1] = a[:, 0], b[:, 0]
            mats[:, 3], mats[:, 4] = a[:, 1], b[:, 1]
            mats[:, 8] = 1.0
            pos = np.zeros((len(tris), 3))
            pos[:, :2] = tris[:, 0]
            pos[:, 2] = z
            for t in range(len(tris)):
                if g >= cap:
                    dropped += 1
                    continue
                geom = geoms[g]
                mj.mjv_initGeom(geom, TRI, one, pos[t], mats[t], rgba)
                geom.specular = 0.0
                g += 1
        scn.ngeom = g
        self.dropped_geoms += dropped

    def _draw_sensing(self, scn, k: int) -> None:
        """Overlay: every finite sensing circle, one ring-mesh geom per robot."""
        mj = self._mj
        one, _, _, MESH = self._consts
        geoms, cap, g, z = scn.geoms, scn.maxgeom, scn.ngeom, self._z
        dropped = 0
        xy = self.positions[k]
        for i, mid, rot, offset in self._rings:
            if self.alive is not None and not self.alive[k, i]:
                continue
            if g >= cap:
                dropped += 1
                continue
            rgba = self.overlay_colors[i].astype(np.float32)
            pos = np.array([xy[i, 0] + offset[0], xy[i, 1] + offset[1], 2 * z + offset[2]])
            geom = geoms[g]
            mj.mjv_initGeom(geom, MESH, one, pos, rot, rgba)
            # Scene geoms address meshes as 2·id (2·id + 1 is the convex hull).
            geom.dataid = 2 * mid
            geom.specular = 0.0
            g += 1
        scn.ngeom = g
        self.dropped_geoms += dropped

    def _draw_trails(self, scn, k: int) -> None:
        """Overlay: every robot's simplified trajectory so far, one flat box per segment."""
        mj = self._mj
        _, _, BOX, _ = self._consts
        geoms, cap, g, z = scn.geoms, scn.maxgeom, scn.ngeom, self._z
        dropped = 0
        half_w = self._line_w / 2
        size = np.array([0.0, half_w, 1e-3 * half_w])
        for i in range(self.n):
            pts = self.trail(i, k)
            if len(pts) < 2:
                continue
            rgba = self.overlay_colors[i].astype(np.float32)
            d = np.diff(pts, axis=0)
            length = np.hypot(d[:, 0], d[:, 1])
            ok = length > 0
            mids = (pts[1:] + pts[:-1])[ok] / 2
            d, length = d[ok], length[ok]
            c, s = d[:, 0] / length, d[:, 1] / length
            for t in range(len(length)):
                if g >= cap:
                    dropped += 1
                    continue
                size[0] = length[t] / 2 + half_w
                geom = geoms[g]
                mj.mjv_initGeom(
                    geom,
                    BOX,
                    size,
                    np.array([mids[t, 0], mids[t, 1], 3 * z]),
                    np.array([c[t], -s[t], 0.0, s[t], c[t], 0.0, 0.0, 0.0, 1.0]),
                    rgba,
                )
                geom.specular = 0.0
                g += 1
        scn.ngeom = g
        self.dropped_geoms += dropped

    def _draw_failed(self, scn, k: int) -> None:
        """Overlay: a grey cross on every failed robot (:mod:`sim.viz.marks`)."""
        pts = self.positions[k, failed(self.alive, k)]
        arm = 2.0 * self.style.robot_px * self.pixel
        self.dropped_geoms += draw_crosses(
            self._mj, scn, self._consts[2], pts, arm, 2 * self._line_w, 4 * self._z, self.light_gain
        )

    def prepare(self, k: int):
        """Geometry for recording index ``k`` that does not need GL (the cell triangles)."""
        return self.cell_triangles(k) if self.style.cells else None

    def render(self, k: int, prepared=None) -> np.ndarray:
        """The frame at recording index ``k`` as an (H, W, 3) uint8 array: :meth:`scene`, then :meth:`decorate`.

        ``prepared`` is what :meth:`prepare` returns for ``k``, if it was computed ahead.
        """
        return self.decorate(self.scene(k, prepared), k)

    def decorate(self, img: np.ndarray, k: int) -> np.ndarray:
        """``img`` with the pixel overlays of recording index ``k`` drawn into it (in place), the HUD last."""
        k = k % len(self.positions)
        for overlay in self.pixel_overlays:
            overlay(img, k)
        return img

    def scene(self, k: int, prepared=None) -> np.ndarray:
        """The frame at recording index ``k`` without the pixel overlays (a new array)."""
        mj = self._mj
        if not -len(self.positions) <= k < len(self.positions):
            raise IndexError(f"frame {k} out of range for a recording of {len(self.positions)} samples")
        k = k % len(self.positions)
        self._frame_cells = prepared if prepared is not None else self.prepare(k)
        if self.raster and not self.overlays:
            # floor and walls do not move: the frame is the background with the overlays filled in
            self.last_geoms = 0
            return self._raster.paint(self._background.copy(), k, self._frame_cells)
        self.poser.set(self.data, self.positions[k])
        if self.alive is not None:  # failed robots grey, waiting ones hidden
            rgba = robot_rgba(self.overlay_colors, self.light_gain, self.alive, k)
            for i in range(self.n):
                self.model.geom_rgba[self.poser.geoms_of(i)] = rgba[i]
        mj.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=CAMERA_NAME, scene_option=self._option)
        scn = self.renderer.scene
        start = scn.ngeom
        for overlay in self.overlays:
            overlay(scn, k)
        self.last_geoms = scn.ngeom - start
        img = self.renderer.render()
        return self._raster.paint(img, k, self._frame_cells) if self.raster else img

    def close(self) -> None:
        """Release the GL context."""
        r = getattr(self, "renderer", None)
        if r is not None:
            r.close()
            self.renderer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def render_frame(
    recording,
    index: int = -1,
    *,
    size: tuple[int, int] = (1280, 720),
    style: RenderStyle | None = None,
    model_xml: str | None = None,
    cells_fn: Callable | None = None,
    overlays: Sequence[Overlay] = (),
    pixel_overlays: Sequence[PixelOverlay] = (),
) -> np.ndarray:
    """Render one frame (recording index ``index``) as an (H, W, 3) uint8 array.

    Needs a GL context (``MUJOCO_GL=egl``); see :class:`FrameRenderer` for the
    parameters.

    Examples
    --------
    It needs a GL context, so this example is not a doctest::

        image = render_frame(recording, 0, size=(640, 360))  # (360, 640, 3) uint8
    """
    with FrameRenderer(
        recording,
        size=size,
        style=style,
        model_xml=model_xml,
        cells_fn=cells_fn,
        overlays=overlays,
        pixel_overlays=pixel_overlays,
    ) as fr:
        return fr.render(index)
