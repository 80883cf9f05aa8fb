"""The compiled kernels of the geometry layer (numba, no Python objects), one module per family.

=================  ==========================================================
``sweep``          the angular sweep of a visibility polygon (eq. 3)
``local_sweep``    the sweep over the walls near a point only, exact within a radius
``grid``           a uniform grid over ∂A: edges near a point, vertices on a ray
``clip``           a star-shaped ring clipped to a disc: C = VP ∩ B (Def. 2)
``exposed``        the exposed boundary of ∪ C_i: H (eq. 2), its gradient (eq. 29)
``exclusive``      the boundary of D \\ ∪ C_j: what one disc alone adds to H
``power_cells``    the range-limited visibility power cells (eq. 10)
``source_arcs``    the boundary arcs of a union of geodesic source discs
``primitives``     point in ring, turn angles, crossings shared by the others
=================  ==========================================================

Examples
--------
>>> import numpy as np
>>> from sim.geometry.kernels import in_polygon
>>> bool(in_polygon(0.5, 0.5, np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]), 0, 4))
True
"""

from sim.geometry.kernels.clip import clip_ring_disc
from sim.geometry.kernels.exclusive import (
    exclusive_pieces,
    nearest_on_pieces,
    pieces_moments,
    uniform_exclusive_area,
)
from sim.geometry.kernels.exposed import exposed_one, uniform_gradient, uniform_union_area
from sim.geometry.kernels.grid import grid_build
from sim.geometry.kernels.local_sweep import limited_sweeps
from sim.geometry.kernels.power_cells import cell_one, cells_all
from sim.geometry.kernels.primitives import in_polygon, reflex_reach, uncovered_probe
from sim.geometry.kernels.source_arcs import source_arcs
from sim.geometry.kernels.sweep import in_closed_domain, sweep, sweep_subset

__all__ = [
    "cell_one",
    "cells_all",
    "clip_ring_disc",
    "exclusive_pieces",
    "exposed_one",
    "grid_build",
    "in_closed_domain",
    "in_polygon",
    "limited_sweeps",
    "nearest_on_pieces",
    "pieces_moments",
    "reflex_reach",
    "source_arcs",
    "sweep",
    "sweep_subset",
    "uncovered_probe",
    "uniform_exclusive_area",
    "uniform_gradient",
    "uniform_union_area",
]
