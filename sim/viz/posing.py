"""Where a model's robot bodies are: the joints (or mocap bodies) a frame writes the recorded positions to."""

from __future__ import annotations

import numpy as np

from sim.errors import RenderError

__all__ = ["RobotPoser"]


class RobotPoser:
    """Writes robot xy positions into ``qpos`` (slide joints or a free joint) or ``mocap_pos``."""

    def __init__(self, model, n: int):
        import mujoco  # lazy: importing sim.viz must not load MuJoCo (or pick its GL back end)

        self.model = model
        self.bodies = []
        self.slides = []  # (robot, qpos address, axis xy, offset)
        self.frees = []  # (robot, qpos address)
        self.mocaps = []  # (robot, mocap id)
        for i in range(n):
            bid = -1
            for name in (f"robot{i}", f"robot_{i}", f"r{i}"):
                bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
                if bid >= 0:
                    break
            if bid < 0:
                raise RenderError(f"the model has no body for robot {i} (looked for 'robot{i}')")
            self.bodies.append(bid)
            base = np.array(model.body_pos[bid][:2], dtype=float)
            if model.body_mocapid[bid] >= 0:
                self.mocaps.append((i, int(model.body_mocapid[bid])))
                continue
            start, count = int(model.body_jntadr[bid]), int(model.body_jntnum[bid])
            kinds = [int(model.jnt_type[j]) for j in range(start, start + count)]
            if kinds and kinds[0] == mujoco.mjtJoint.mjJNT_FREE:
                self.frees.append((i, int(model.jnt_qposadr[start])))
                continue
            slides = [
                j
                for j, kind in zip(range(start, start + count), kinds, strict=True)
                if kind == mujoco.mjtJoint.mjJNT_SLIDE
            ]
            if len(slides) < 2:
                raise RenderError(
                    f"robot {i} (body {bid}) has neither two slide joints, a free joint, nor mocap"
                )
            for j in slides:
                axis = np.array(model.jnt_axis[j][:2], dtype=float)
                adr = int(model.jnt_qposadr[j])
                # a slide joint puts the body at pos + axis (qpos - ref), and qpos0 holds ref
                self.slides.append((i, adr, axis, float(axis @ base - model.qpos0[adr])))

    def set(self, data, xy: np.ndarray) -> None:
        for i, adr, axis, offset in self.slides:
            data.qpos[adr] = axis @ xy[i] - offset
        for i, adr in self.frees:
            data.qpos[adr : adr + 2] = xy[i]
        for i, mid in self.mocaps:
            data.mocap_pos[mid, :2] = xy[i]

    def geoms_of(self, i: int) -> np.ndarray:
        return np.flatnonzero(self.model.geom_bodyid == self.bodies[i])
