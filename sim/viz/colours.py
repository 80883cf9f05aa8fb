"""Colours of the drawings: the robot palette (shared with the MJCF model) and the figures' own.

Examples
--------
>>> robot_colors(2).shape, CURVE_COLOURS[0]
((2, 4), 'tab:red')
"""

from __future__ import annotations

from sim.world.colours import robot_colors

__all__ = [
    "CURVE_COLOURS",
    "END_COLOUR",
    "FAILED_COLOUR",
    "FAILED_RGB",
    "HOLE_COLOUR",
    "START_COLOUR",
    "robot_colors",
]

CURVE_COLOURS = ("tab:red", "tab:green", "tab:blue", "tab:orange", "tab:purple", "tab:brown", "tab:pink")
"""Colours of the H(t) curves of one coverage figure, in order (Fig. 14 compares several runs)."""

START_COLOUR = "red"
"""Robots' initial positions in the trajectory panel of Fig. 9."""

END_COLOUR = "green"
"""Robots' final positions in the trajectory panel of Fig. 9."""

HOLE_COLOUR = "0.75"
"""Fill of the holes (obstacles) of A in the figures (a matplotlib grey level)."""

FAILED_RGB = (115, 115, 115)
"""Failed robots in the video (their bodies and crosses), as 8-bit RGB."""

FAILED_COLOUR = tuple(c / 255 for c in FAILED_RGB)
"""The same grey for the figures (a cross on a failed robot, the failure lines of H(t))."""
