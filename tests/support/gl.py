"""Whether an offscreen GL context can be made (MUJOCO_GL, set in tests/conftest.py), as a skip marker."""

from __future__ import annotations

import os

import mujoco
import pytest


def gl_reason() -> str | None:
    """Why no offscreen GL context can be made here, or None if one can."""
    try:
        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
        mujoco.Renderer(model, 32, 32).close()
    except Exception as exc:  # any GL failure (no EGL, no display) means: skip, and say why
        return f"no offscreen GL context with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: {exc}"
    return None


_NO_GL = gl_reason()
needs_gl = pytest.mark.skipif(_NO_GL is not None, reason=_NO_GL or "")
"""Skip a test that renders when there is no offscreen GL context (the reason is reported)."""
