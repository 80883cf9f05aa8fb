"""The paper's law for sensors of unlimited range: eq. (34), the r → ∞ case of eq. (17).

Source: Kantaros, Thanou & Tzes (2015), Sec. 3, Remark 3 (second point): with
sensors of unlimited range (the sensing model of Lu, Choi & Wang (2011), as
Kantaros et al. describe it)
∂V_i ∩ ∂B_i is empty (R_∞ exceeds the diameter of A, so no arc of ∂B_i lies
inside A) and the law (17) keeps only its frontier term,

    u_i = proj_∂A(u_i,b),   u_i,b = Σ_l −n_o/‖p_r,l − x_i‖ ∫_{δmin}^{δmax} φ(p_r,l + δ n_p) δ dδ   (34)

over the frontier pieces P_i of i's (now unlimited) power cell.  This is the
paper's own gradient law, not Lu et al.'s: theirs is, as Kantaros et al.
describe it, a Lloyd law on the visibility-based Voronoi diagram that discards
disconnected parts of cells (Sec. 1, Remark 1), implemented after that
description (Lu, Choi & Wang's own text was not available) in
:mod:`controllers.visibility_voronoi_lloyd`.

Derivation of the uniform-φ form.  A point of a frontier is q = p_r + δ n_p
(eq. 23), n_p = (p_r − x_i)/‖p_r − x_i‖, δ = ‖q − p_r‖.  Since p_r does not
move, ∂q/∂x_i = δ ∂n_p/∂x_i (eq. 24), and n_oᵀ ∂n_p/∂x_i = −n_oᵀ/‖p_r − x_i‖
(eq. 27, n_o ⊥ n_p).  So the frontier's outward motion under dx is
−δ n_o·dx/‖p_r − x_i‖: moving against n_o (away from the shadow side) swings
the frontier into the shadow and grows the cell, hence the minus sign of
eq. (28).  With φ ≡ c the inner integral is c ∫ δ dδ = c (δmax² − δmin²)/2 and
δ measures from p_r, so

    u_i,b = Σ_l −n_o c (‖p_b,l − p_r,l‖² − ‖p_a,l − p_r,l‖²) / (2 ‖p_r,l − x_i‖),

with c = 1/|A| for the uniform density of H (eq. 2).  The gain multiplies
|A| · u_i,b (:func:`controllers.base.covered_area_gradient`), as in the paper's
law: for the uniform density that is the same sum with c = 1, the gradient of
the covered area, so no |A| is needed.

Implementation: a thin wrapper around the paper's controller
(``VisibilityPowerController(unlimited=True)``: every radius, the robot's and
its neighbours', treated as unlimited), so the frontier term is the one tested
there, with the boundary projection of eqs. (30-31) and the same speed limits.  What of A
it uses is what the paper's law uses: the robot's own visibility polygon and
those broadcast by the robots in B_c^i; no map.  Its coverage is scored by
the true, range-limited H by whoever runs it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from controllers.base import LocalView, check_gains, check_view
from controllers.visibility_power import VisibilityPowerController, local_gradient
from sim.errors import InvalidParameter

__all__ = ["PaperUnlimitedController"]

_PAPER_DEFAULTS = {f.name: f.default for f in dataclasses.fields(VisibilityPowerController)}


@dataclass(frozen=True)
class PaperUnlimitedController:
    """The paper's law with every sensor unlimited: eq. (34).

    Parameters
    ----------
    gain : float
        Positive finite gain (1/s) on the gradient of the covered area, as in
        ``VisibilityPowerController``.
    max_speed : float
        Positive speed limit (length units per second); ``inf``, the default, for none.
    max_turn_rate : float
        The paper controller's cap on the speed near a reflex vertex, in rad/s
        (see ``VisibilityPowerController``), with the same default.

    Notes
    -----
    The law is exact when the local view was built with unlimited radii
    (``r = inf``): B_c^i (radius r_i + R_max, eq. 12) then holds every robot, as
    unlimited sensors need.  A view built with finite radii knows only the
    robots within r_i + R_max, and the law then ignores the cells of the others
    (eq. 34 with range-limited communication).

    Examples
    --------
    In the unit-area L of the test catalogue, a robot at (0.75, 0.25) sees one
    frontier, from the reflex vertex (0.5, 0.5) to (0, 1): δmax² = 1/2,
    ‖p_r − x‖ = √2/4, n_o = (1, 1)/√2, so u = −(1, 1)/√2 · (1/4)/(√2/4) = (−½, −½).

    >>> import math
    >>> from controllers.base import local_views
    >>> from sim.geometry.environment import Environment
    >>> env = Environment([(0, 0), (1, 0), (1, 0.5), (0.5, 0.5), (0.5, 1.5), (0, 1.5)])
    >>> law = PaperUnlimitedController()
    >>> np.round(law.gradient(local_views(env, [(0.75, 0.25)], [math.inf])[0]), 12).tolist()
    [-0.5, -0.5]
    """

    gain: float = _PAPER_DEFAULTS["gain"]
    max_speed: float = _PAPER_DEFAULTS["max_speed"]
    max_turn_rate: float = _PAPER_DEFAULTS["max_turn_rate"]
    _law: VisibilityPowerController = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        name = type(self).__name__
        check_gains(name, self.gain, self.max_speed)
        try:
            law = VisibilityPowerController(
                gain=self.gain,
                max_speed=self.max_speed,
                max_turn_rate=self.max_turn_rate,
                unlimited=True,
                escape=False,  # eq. (34) as published: escape is an opt-in extension
            )
        except InvalidParameter as exc:
            if exc.key is None:
                raise InvalidParameter(f"{name}: {exc}") from None
            raise InvalidParameter(name, exc.key, exc.reason) from None
        object.__setattr__(self, "_law", law)

    def gradient(self, view: LocalView) -> np.ndarray:
        """u_i,b of eq. (34) from robot i's local view (∂H/∂x_i, H a fraction; before projection, gain and limits)."""
        check_view(type(self).__name__, view)
        return local_gradient(view, unlimited=True)

    def __call__(self, view: LocalView) -> np.ndarray:
        check_view(type(self).__name__, view)
        return self._law(view)
