"""The step's change of H computed with the map: the reference the map-free line search is checked against.

Not independent of the code under test (it uses :func:`sim.geometry.coverage` and the visibility
sweep), which is why it is not in :mod:`tests.support.oracle`: the exact change of the local H
that the tests set the law's map-free steps (:mod:`controllers.local_check`) against.
"""

from __future__ import annotations

import numpy as np

from controllers.local_check import discs_within
from sim.geometry import coverage
from sim.geometry.visibility import visibility

__all__ = ["local_step_gain"]


def local_step_gain(env, view, target, unlimited: bool = False) -> float:
    """ΔH_i with the map: the change of H when robot i alone moves to ``target`` and its neighbours stay.

    The oracle of the map-free line search: H({i} ∪ N_i) at ``target`` − H({i} ∪ N_i) now, with
    N_i the neighbours whose discs can meet C_i at either position and the VP at ``target``
    computed from the map, each H exact (:func:`sim.geometry.coverage`, circles as arcs); it equals
    |C_i(new) \\ ∪_j C_j| − |C_i(old) \\ ∪_j C_j| (φ-weighted), since the others' union does not change.

    Examples
    --------
    >>> import math
    >>> from controllers.base import local_view
    >>> from sim.geometry import Environment
    >>> env = Environment([(0, 0), (8, 0), (8, 4), (0, 4)])
    >>> view = local_view(env, [(2.5, 2.0), (3.5, 2.0)], [1.0, 1.0], 0)
    >>> lens = 2 * math.acos(0.5) - math.sqrt(0.75)  # the overlap of two unit discs 1 apart
    >>> gain = local_step_gain(env, view, (1.5, 2.0))  # moving 1 away frees the lens
    >>> abs(gain * env.area - lens) < 1e-12
    True
    """
    target = np.asarray(env.check_inside(target, f"robot {view.index}: step target"), float)
    reach = float(np.hypot(*(target - view.position)))
    r_i, radii, meets = discs_within(view, reach, unlimited)
    near = np.flatnonzero(meets)
    pos = np.vstack(
        [view.position[None, :], np.asarray(view.neighbour_positions, float).reshape(-1, 2)[near]]
    )
    rads = np.concatenate([[r_i], radii[near]])
    vis = [view.visibility] + [view.neighbour_visibility[k] for k in near]
    old = coverage(env, pos, rads, view.density, vis)
    pos[0] = target
    vis[0] = visibility(env, target)
    return coverage(env, pos, rads, view.density, vis) - old
