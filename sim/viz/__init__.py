"""Layer 5, drawing: videos rendered from a recording (offscreen EGL) and matplotlib figures.

Modules:

* :mod:`sim.viz.render`: the public names of video rendering, and its benchmark;
* :mod:`sim.viz.frames`: :class:`~sim.viz.frames.FrameRenderer`, one frame with its overlays;
* :mod:`sim.viz.video`: :func:`~sim.viz.video.render_video`, the frame plan and the encoder;
* :mod:`sim.viz.style`: :class:`~sim.viz.style.RenderStyle`, the view, the frame size that fits A;
* :mod:`sim.viz.hud`: the strip under the map (time, H(t) and its plot, the scale bar);
* :mod:`sim.viz.raster`: the overlays drawn into the pixels, for large swarms;
* :mod:`sim.viz.cellworker`: the worker process that computes cells ahead of the renderer;
* :mod:`sim.viz.shapes`: drawing geometry (cell triangles, ring mesh, trail simplification);
* :mod:`sim.viz.colours`: the robot palette and the figures' colours;
* :mod:`sim.viz.plots`: the paper's figures.

This package imports none of them, so that the cell worker process, which
imports :mod:`sim.viz.cellworker` and starts while a video waits for it,
loads only the geometry; ``from sim.viz.render import render_video`` and
``from sim.viz.plots import write_run_plots`` are the entry points.  Importing
those is cheap too: mujoco and matplotlib load when a function first needs them.
"""
