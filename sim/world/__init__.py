"""Layer 3, the MuJoCo world: MJCF walls and slide-joint robots, the simulation loop, ray-cast sensing.

Examples
--------
>>> import controllers
>>> from sim.geometry import Environment
>>> from sim.world import World
>>> env = Environment([(0, 0), (2, 0), (2, 2), (0, 2)])
>>> world = World(env, [(0.5, 0.5), (1.5, 1.2)], [0.6, 0.8], controllers.make("visibility-power"))
>>> len(world.run(0.1).times)
3
"""

from sim.errors import WorldError
from sim.world.colours import robot_colors
from sim.world.loop import (
    MIN_RAYS,
    SENSING,
    StepTiming,
    World,
    WorldConfig,
    control_steps,
    substeps,
)
from sim.world.mjcf import (
    CONTACTS,
    DEFAULT_OPTIONS,
    MJCFOptions,
    build,
    check_robots,
    default_body_radius,
    resolved,
    wall_pieces,
)
from sim.world.raycast import RaySensor, crosscheck, rays_to_visibility, visibility_from_rays
from sim.world.recording import FiredEvent, Recording
from sim.world.walls import hold_on_boundary

__all__ = [
    "CONTACTS",
    "DEFAULT_OPTIONS",
    "MIN_RAYS",
    "SENSING",
    "FiredEvent",
    "MJCFOptions",
    "RaySensor",
    "Recording",
    "StepTiming",
    "World",
    "WorldConfig",
    "WorldError",
    "build",
    "check_robots",
    "control_steps",
    "crosscheck",
    "default_body_radius",
    "hold_on_boundary",
    "rays_to_visibility",
    "resolved",
    "robot_colors",
    "substeps",
    "visibility_from_rays",
    "wall_pieces",
]
