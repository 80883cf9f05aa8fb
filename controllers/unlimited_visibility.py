"""Baseline: the unlimited-range visibility law (Lu, Choi & Wang 2011), the r → ∞ case of eq. (34).

Source: B. Lu, J. Choi, Y. Wang ("visibility-based Voronoi diagram" coverage
with omnidirectional cameras of unlimited range, 2011), in the form the paper
gives it in Remark 3: with unlimited sensors ∂V_i ∩ ∂B_i is empty (R_∞ exceeds
the diameter of A, so no arc of ∂B_i lies inside A) and the law (17) keeps
only its frontier term,

    u_i = proj_∂A(u_i,b),   u_i,b = Σ_l −n_o/‖p_r,l − x_i‖ ∫_{δmin}^{δmax} φ(p_r,l + δ n_p) δ dδ   (34)

over the frontier pieces P_i of i's (now unlimited) power cell.

Derivation of the uniform-φ form.  A point of a frontier is q = p_r + δ n_p
(eq. 23), n_p = (p_r − x_i)/‖p_r − x_i‖, δ = ‖q − p_r‖.  Since p_r does not
move, ∂q/∂x_i = δ ∂n_p/∂x_i (eq. 24), and n_oᵀ ∂n_p/∂x_i = −n_oᵀ/‖p_r − x_i‖
(eq. 27, n_o ⊥ n_p).  So the frontier's outward motion under dx is
−δ n_o·dx/‖p_r − x_i‖: moving against n_o (away from the shadow side) swings
the frontier into the shadow and grows the cell, hence the minus sign of
eq. (28).  With φ ≡ c the inner integral is c ∫ δ dδ = c (δmax² − δmin²)/2 and
δ measures from p_r, so

    u_i,b = Σ_l −n_o c (‖p_b,l − p_r,l‖² − ‖p_a,l − p_r,l‖²) / (2 ‖p_r,l − x_i‖),

with c = 1/|A| for the uniform density of H (eq. 2).

Implementation: a thin wrapper around the paper's controller
(``controllers.visibility_power.local_gradient`` with every radius, the
robot's and its neighbours', treated as unlimited), so the frontier term is
the one tested there, with the boundary projection of eqs. (30-31).  What of A
it uses is what the paper's law uses: the robot's own visibility polygon and
those broadcast by the robots in B_c^i; no map.  Its coverage is scored by
the true, range-limited H by whoever runs it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import LocalView, limit_speed
from controllers.euclidean_power import _check_gains
from controllers.visibility_power import local_gradient, project_at_boundary

__all__ = ["UnlimitedVisibilityController"]


@dataclass(frozen=True)
class UnlimitedVisibilityController:
    """Lu-Choi-Wang (2011) unlimited-range visibility coverage: eq. (34).

    Parameters
    ----------
    gain : float
        Positive finite gain on the gradient (units 1/length: H is a fraction).
    max_speed : float
        Positive speed limit (``inf`` for none); the direction is kept.

    Examples
    --------
    In the unit-area L of the test catalogue, a robot at (0.75, 0.25) sees one
    frontier, from the reflex vertex (0.5, 0.5) to (0, 1): δmax² = 1/2,
    ‖p_r − x‖ = √2/4, n_o = (1, 1)/√2, so u = −(1, 1)/√2 · (1/4)/(√2/4) = (−½, −½).

    >>> from controllers.base import local_views
    >>> from sim.environment import Environment
    >>> env = Environment([(0, 0), (1, 0), (1, 0.5), (0.5, 0.5), (0.5, 1.5), (0, 1.5)])
    >>> law = UnlimitedVisibilityController(gain=1.0, max_speed=10.0)
    >>> np.round(law(local_views(env, [(0.75, 0.25)], [0.1])[0]), 12).tolist()
    [-0.5, -0.5]
    """

    gain: float = 1.0
    max_speed: float = 0.2

    def __post_init__(self):
        _check_gains(type(self).__name__, self.gain, self.max_speed)

    def gradient(self, view: LocalView) -> np.ndarray:
        """u_i,b of eq. (34) from robot i's local view (before projection, gain and limit)."""
        if not isinstance(view, LocalView):
            raise TypeError(
                f"{type(self).__name__} must be called on a controllers.base.LocalView, got {type(view).__name__}"
            )
        p = np.asarray(view.position, dtype=float)
        if p.shape != (2,) or not np.isfinite(p).all():
            raise ValueError(f"robot {view.index}: position {p.tolist()} is not a finite (x, y) pair")
        return local_gradient(view, unlimited=True)

    def __call__(self, view: LocalView) -> np.ndarray:
        return limit_speed(project_at_boundary(view, self.gradient(view)), self.gain, self.max_speed)
