"""What a run of the world recorded, and its ``trajectory.npz`` file (:meth:`Recording.save`)."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.errors import InvalidInput
from sim.geometry import Environment
from sim.io import atomic_path

__all__ = ["FiredEvent", "Recording"]


@dataclass(frozen=True)
class FiredEvent:
    """A robot event as it happened: scheduled at ``time``, fired at ``fired_at`` (the first control
    step at or after it), and H just before and just after it, at the same positions.

    Examples
    --------
    >>> e = FiredEvent(10.0, 3, "fail", 10.0, 0.62, 0.55)
    >>> FiredEvent.from_json(e.to_json()) == e
    True
    """

    time: float
    robot: int
    kind: str
    fired_at: float
    coverage_before: float
    coverage_after: float

    def to_json(self) -> dict:
        """The event as a JSON table (metrics.json, trajectory.npz's metadata)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, table: dict) -> FiredEvent:
        """The event of a table written by :meth:`to_json`."""
        return cls(
            time=float(table["time"]),
            robot=int(table["robot"]),
            kind=str(table["kind"]),
            fired_at=float(table["fired_at"]),
            coverage_before=float(table["coverage_before"]),
            coverage_after=float(table["coverage_after"]),
        )


@dataclass(frozen=True, eq=False)
class Recording:
    """What a run recorded; T records of n robots.

    Attributes
    ----------
    env : Environment
    radii : ndarray, shape (n,)
    times : ndarray, shape (T,)
    positions : ndarray, shape (T, n, 2)
    coverage : ndarray, shape (T,)
        H(t), eq. (2): the covered fraction of A (φ-weighted), from the true (analytic) visibility.
    cell_areas : ndarray, shape (T, n)
        |W_i| of the range-limited visibility power diagram (Algorithm 1).
    neighbours : tuple
        T tuples of n tuples: D_i^r (eq. 11), the robots whose cells border W_i.
    max_coverage : float
        C_max = min(Σ|B_i|/|A|, 1).
    warnings : tuple of str
        MuJoCo warnings raised during the run, one line per kind.
    controller : str
        ``repr`` of the control law.
    wall_seconds : float
        Wall-clock time of the run.
    sensing, rays, sim_dt, ctrl_dt, seed
        The world's configuration.
    alive : ndarray of bool, shape (T, n), or None
        Which robots were in play at each record (:mod:`controllers.events`): a
        failed robot, or one that has not joined yet, is not (its position is
        where it stopped, or where it will join; its cell area is 0 and its
        neighbour set empty).  ``None``: a run without events, every robot in play.
    events : tuple of FiredEvent
        The failures and arrivals that fired during the run, in order.

    With events, ``max_coverage`` is C_max of the robots in play at the end.
    """

    env: Environment
    radii: np.ndarray
    times: np.ndarray
    positions: np.ndarray
    coverage: np.ndarray
    cell_areas: np.ndarray
    neighbours: tuple
    max_coverage: float
    warnings: tuple = ()
    controller: str = ""
    wall_seconds: float = 0.0
    sensing: str = "analytic"
    rays: int = 0
    sim_dt: float = math.nan
    ctrl_dt: float = math.nan
    seed: int = 0
    alive: np.ndarray | None = None
    events: tuple = ()

    @property
    def alive_mask(self) -> np.ndarray:
        """:attr:`alive` as a (T, n) array, every robot in play if there were no events."""
        if self.alive is not None:
            return self.alive
        return np.ones(self.positions.shape[:2], dtype=bool)

    def save(self, path) -> Path:
        """Write the recording to ``path`` (.npz), atomically; return the path.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> env = Environment([(0, 0), (1, 0), (1, 1), (0, 1)])
        >>> rec = Recording(env, np.array([0.3]), np.array([0.0]), np.zeros((1, 1, 2)) + 0.5,
        ...                 np.array([0.28]), np.array([[0.28]]), (((),),), 0.28)
        >>> p = rec.save(pathlib.Path(tempfile.mkdtemp()) / "run.npz")
        >>> Recording.load(p, env).neighbours
        (((),),)
        """
        path = Path(path)
        meta = {
            "env": self.env.to_json(),
            "neighbours": [[list(nb) for nb in step] for step in self.neighbours],
            "max_coverage": self.max_coverage,
            "warnings": list(self.warnings),
            "controller": self.controller,
            "wall_seconds": self.wall_seconds,
            "sensing": self.sensing,
            "rays": self.rays,
            "sim_dt": self.sim_dt,
            "ctrl_dt": self.ctrl_dt,
            "seed": self.seed,
        }
        extra = {}
        if self.alive is not None:  # a run without events writes the file it always wrote
            meta["events"] = [e.to_json() for e in self.events]
            extra["alive"] = np.asarray(self.alive, dtype=bool)
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            np.savez(
                fh,
                radii=self.radii,
                times=self.times,
                positions=self.positions,
                coverage=self.coverage,
                cell_areas=self.cell_areas,
                meta=np.array(json.dumps(meta)),
                **extra,
            )
        return path

    @classmethod
    def load(cls, path, env: Environment) -> Recording:
        """Read a recording saved by :meth:`save`; ``env`` must be the environment it was made in."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in ("radii", "times", "positions", "coverage", "cell_areas")}
                arrays["alive"] = z["alive"] if "alive" in z.files else None
                meta = json.loads(str(z["meta"]))
        except (OSError, KeyError, ValueError) as exc:
            raise InvalidInput(f"{path}: not a recording saved by Recording.save ({exc})") from None
        stored = meta["env"]
        same = np.array_equal(np.asarray(stored["outer"], float), env.outer) and len(stored["holes"]) == len(
            env.holes
        )
        same = same and all(
            np.array_equal(np.asarray(h, float), g) for h, g in zip(stored["holes"], env.holes, strict=True)
        )
        if not same:
            raise InvalidInput(
                f"{path}: recorded in environment {stored['name']!r}, which differs from {env.name!r}"
            )
        return cls(
            env=env,
            neighbours=tuple(tuple(tuple(nb) for nb in step) for step in meta["neighbours"]),
            max_coverage=float(meta["max_coverage"]),
            warnings=tuple(meta["warnings"]),
            controller=meta["controller"],
            wall_seconds=float(meta["wall_seconds"]),
            sensing=meta["sensing"],
            rays=int(meta["rays"]),
            sim_dt=float(meta["sim_dt"]),
            ctrl_dt=float(meta["ctrl_dt"]),
            seed=int(meta["seed"]),
            events=tuple(FiredEvent.from_json(e) for e in (meta["events"] if "events" in meta else ())),
            **arrays,
        )
