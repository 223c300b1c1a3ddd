"""Choose MuJoCo's off-screen OpenGL backend before `mujoco` is first imported.

MuJoCo reads the `MUJOCO_GL` environment variable once, when `mujoco` is imported, and
picks its `GLContext` from it; PyOpenGL likewise fixes its platform on first import. So the
choice has to be made here, at the top of the package's `__init__`, before `model.py`
imports `mujoco`.

Order of preference: a value the user already set (respected as is); else "egl" (Mesa's EGL
renders on a headless machine without a GPU, through llvmpipe, and a vendor EGL uses the
GPU); else "osmesa" when only libOSMesa is installed. When neither library loads, nothing
is set and `BACKEND_PROBLEM` says why; `pd_mujoco.viz.render` turns that into one clear error
the first time a renderer is made (the physics never needs OpenGL). When `mujoco` was
imported before this package (so it read no `MUJOCO_GL` and chose GLFW, which needs a
display), `offscreen_context_class` hands the renderer the probed backend's context, and
`offscreen_renderer` makes a `mujoco.Renderer` on it (swapping mujoco's `GLContext` class
only while the renderer is built).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # mujoco must not be imported before `settle_backend` runs
    import mujoco

__all__ = ["settle_backend", "probe_backend", "offscreen_context_class", "offscreen_renderer", "BACKEND_PROBLEM"]

#: Why no off-screen backend could be chosen ("" when one was).
BACKEND_PROBLEM = ""

#: Backend name -> shared-library base names that must load for it.
_LIBRARIES = {"egl": ("EGL",), "osmesa": ("OSMesa",)}


def _loads(names: tuple[str, ...]) -> bool:
    for name in names:
        found = ctypes.util.find_library(name)
        candidates = [found] if found else []
        candidates += [f"lib{name}.so.1", f"lib{name}.so"]
        for candidate in candidates:
            try:
                ctypes.CDLL(candidate)
                break
            except OSError:
                continue
        else:
            return False
    return True


def probe_backend() -> str:
    """The off-screen backend this machine can load ("egl", "osmesa"), or "" (see BACKEND_PROBLEM)."""
    global BACKEND_PROBLEM
    for backend, libs in _LIBRARIES.items():
        if _loads(libs):
            BACKEND_PROBLEM = ""
            return backend
    BACKEND_PROBLEM = "neither libEGL nor libOSMesa could be loaded (install Mesa's libegl1 or libosmesa6)"
    return ""


def settle_backend() -> str:
    """Set `MUJOCO_GL` (if unset and `mujoco` not yet imported); return the value in force.

    Returns "" when no backend could be chosen (see `BACKEND_PROBLEM`) or `mujoco` was
    imported first with `MUJOCO_GL` unset (then `offscreen_context_class` repairs it).
    """
    chosen = os.environ.get("MUJOCO_GL", "")
    if chosen or "mujoco" in sys.modules:
        return chosen  # the user's choice, or too late to choose: mujoco has read it
    backend = probe_backend()
    if backend:
        os.environ["MUJOCO_GL"] = backend
    return backend


def offscreen_context_class() -> type | None:
    """The GLContext class an off-screen renderer should use, or None for mujoco's own.

    None when mujoco already picked an off-screen backend, or when the user set
    `MUJOCO_GL` (respected as is). When `mujoco` was imported before this package with
    `MUJOCO_GL` unset, mujoco fell back to GLFW, which needs a display; then the probed
    backend's context class is returned (importing it sets PyOpenGL's platform, if unset).
    Raises RuntimeError when no off-screen backend is available.
    """
    from mujoco.rendering.classic import gl_context

    current = getattr(gl_context, "GLContext", None)
    module = getattr(current, "__module__", "")
    if module in ("mujoco.egl", "mujoco.osmesa") or os.environ.get("MUJOCO_GL"):
        return None
    backend = probe_backend()
    if not backend:
        raise RuntimeError(f"no off-screen OpenGL backend for rendering: {BACKEND_PROBLEM}")
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        else:
            from mujoco.osmesa import GLContext
    except ImportError as err:
        raise RuntimeError(f"no off-screen OpenGL backend for rendering: {backend} failed to load ({err})") from None
    return GLContext


def offscreen_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A `mujoco.Renderer` (height x width px) on an off-screen context, or one `RuntimeError`
    saying why not. Call it after `mujoco` is imported (the package's `__init__` does)."""
    import mujoco
    from mujoco.rendering.classic import renderer as classic

    context_class = offscreen_context_class()
    backend = os.environ.get("MUJOCO_GL", "") or getattr(context_class, "__module__", "")
    saved = classic.gl_context.GLContext
    try:
        if context_class is not None:
            # Scoped: the Renderer reads the class once, at construction; put mujoco's back.
            classic.gl_context.GLContext = context_class
        return mujoco.Renderer(model, height, width)
    except Exception as err:  # the backends fail with assorted ImportError/GLError/OSError types
        raise RuntimeError(
            f"no off-screen OpenGL backend works: {backend or 'MUJOCO_GL unset'} failed ({err}); "
            "install Mesa's EGL (libegl1) or OSMesa (libosmesa6), or set MUJOCO_GL=egl/osmesa "
            "before pd_mujoco or mujoco is imported"
        ) from None
    finally:
        classic.gl_context.GLContext = saved
