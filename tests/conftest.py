"""Import the package before any test module imports mujoco, so that MUJOCO_GL is settled
(pd_mujoco.viz._gl) before mujoco reads it; otherwise mujoco falls back to GLFW, which warns
without a display. (That order is tested on its own, in a subprocess, in test_render.py.)"""

import os

os.environ.setdefault("MPLBACKEND", "Agg")  # the library sets no backend
import pd_mujoco  # noqa: F401
