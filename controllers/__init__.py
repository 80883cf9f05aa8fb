"""Control layer: the power diagrams and the coverage laws.

Every law is a frozen dataclass, callable on one robot's
:class:`controllers.base.LocalView`; :func:`make` builds one from a kind name
and a parameter table (as read from a scenario file).
"""

from __future__ import annotations

import dataclasses

from controllers.euclidean_power import EuclideanPowerController
from controllers.geodesic_power import GeodesicPowerController
from controllers.paper_unlimited import PaperUnlimitedController
from controllers.visibility_power import VisibilityPowerController
from controllers.visibility_voronoi_lloyd import VisibilityVoronoiLloydController
from sim.errors import InvalidParameter

__all__ = [
    "KINDS",
    "EuclideanPowerController",
    "GeodesicPowerController",
    "PaperUnlimitedController",
    "VisibilityPowerController",
    "VisibilityVoronoiLloydController",
    "controller_class",
    "make",
]

KINDS = {
    "visibility-power": VisibilityPowerController,
    "euclidean-power": EuclideanPowerController,
    "paper-unlimited": PaperUnlimitedController,
    "geodesic-power": GeodesicPowerController,
    "visibility-voronoi-lloyd": VisibilityVoronoiLloydController,
}
"""Controller kind (the scenario file's ``controller.kind``) → law class."""


def controller_class(kind: str):
    """The class for ``kind``; :class:`~sim.errors.InvalidParameter` naming the kind if it is unknown."""
    try:
        return KINDS[kind]
    except KeyError:
        raise InvalidParameter(
            f"unknown controller kind {kind!r}; known: {', '.join(sorted(KINDS))}"
        ) from None


def make(kind: str, params: dict | None = None):
    """Build the controller ``kind`` from ``params``, rejecting unknown parameters.

    Examples
    --------
    >>> make("visibility-power", {"gain": 2.0})
    VisibilityPowerController(gain=2.0, max_speed=inf, max_turn_rate=1.0, unlimited=False, line_search=False, max_halvings=8, slide=True, escape=False, take_turns=True, max_step=0.25, reversal='slide')
    >>> make("visibility-power", {"gian": 2.0})
    Traceback (most recent call last):
    ...
    sim.errors.InvalidParameter: controller 'visibility-power': unknown parameter 'gian'; known: gain, max_speed, max_turn_rate, unlimited, line_search, max_halvings, slide, escape, take_turns, max_step, reversal
    """
    cls = controller_class(kind)
    params = dict(params or {})
    known = [f.name for f in dataclasses.fields(cls) if f.init]
    for key in params:
        if key not in known:
            raise InvalidParameter(
                f"controller {kind!r}: unknown parameter {key!r}; known: {', '.join(known)}"
            )
    return cls(**params)
