"""Lazy MuJoCo import that selects a headless OpenGL back-end first."""

from __future__ import annotations

import os
import sys
from types import ModuleType

from sloshlab._optional import require

__all__ = ["mujoco"]


def mujoco() -> ModuleType:
    """Import MuJoCo (the ``sim`` extra), defaulting ``MUJOCO_GL`` to ``egl`` on Linux.

    MuJoCo reads ``MUJOCO_GL`` once, when it is first imported, so the default is set
    here, before that import: EGL renders offscreen without a display (Mesa's software
    EGL on a CPU-only machine). A value the user set is kept.
    """
    if "mujoco" not in sys.modules and sys.platform.startswith("linux"):
        os.environ.setdefault("MUJOCO_GL", "egl")
    return require("mujoco", extra="sim", purpose="sloshlab.simulation")
