"""Choose MuJoCo's off-screen OpenGL backend, whatever the import order; keep renderers for reuse.

MuJoCo reads the `MUJOCO_GL` environment variable once, when `mujoco` is imported, and
picks its `GLContext` from it (unset: GLFW, which needs a display); PyOpenGL likewise fixes
its platform on first import. `settle_backend` runs at the top of the package's
`__init__`, before `model.py` imports `mujoco`:

- `MUJOCO_GL` already set: the user's choice, respected as is.
- `mujoco` not yet imported: `MUJOCO_GL` is set to "egl" (Mesa's EGL renders on a headless
  machine without a GPU, through llvmpipe, and a vendor EGL uses the GPU), else "osmesa"
  when only libOSMesa is installed.
- `mujoco` imported first, with no display (`DISPLAY` and `WAYLAND_DISPLAY` unset): mujoco
  chose GLFW, which cannot draw here, so its `GLContext` is replaced by the probed backend's
  (for every `mujoco.Renderer`, the user's own included) and `MUJOCO_GL` is set for what is
  imported later (dm_control). With a display, GLFW is kept.

When nothing works `BACKEND_PROBLEM` says why, in one line naming the fix (install Mesa's
EGL, or set `MUJOCO_GL=egl` before importing mujoco); `offscreen_renderer` raises it the
first time a renderer is made (the physics never needs OpenGL).

Renderers are kept for reuse: making one costs 0.2-0.3 s on a CPU-only Mesa (most of it
MuJoCo's `MjrContext`: textures, shadow map, fonts) and its first frame 0.1 s more
(shaders compiled), a fifth of a 60-frame 640x480 video. `lend_renderer(key, make)` hands
out the idle renderer kept under `key` (or makes one) and `keep_renderer` takes it back;
at most `KEEP_IDLE` stay idle (the least recently used beyond that are closed), the rest
are closed at exit (`close_idle`), and a forked child forgets its parent's (their OpenGL
state does not survive a fork). With EGL a kept renderer's context is made current nowhere,
so another thread may take it; with other backends it stays with the thread that made it.
"""

from __future__ import annotations

import atexit
import ctypes
import ctypes.util
import os
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # mujoco must not be imported before `settle_backend` runs
    import mujoco

__all__ = [
    "settle_backend",
    "probe_backend",
    "offscreen_renderer",
    "lend_renderer",
    "keep_renderer",
    "close_idle",
    "BACKEND_PROBLEM",
    "KEEP_IDLE",
]

#: Why no off-screen backend could be chosen ("" when one was).
BACKEND_PROBLEM = ""

#: Backend name -> shared-library base names that must load for it.
_LIBRARIES = {"egl": ("EGL",), "osmesa": ("OSMesa",)}

#: The fix for a mujoco imported too early, as every message words it.
_FIX = "set MUJOCO_GL=egl (or osmesa) before importing mujoco"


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


def _replace_glfw(backend: str) -> str:
    """Swap the GLFW `GLContext` an early `import mujoco` chose for `backend`'s; "" if it cannot."""
    global BACKEND_PROBLEM
    platform = os.environ.get("PYOPENGL_PLATFORM", "")
    if "OpenGL" in sys.modules and platform.lower() != backend:
        BACKEND_PROBLEM = f"mujoco and PyOpenGL were imported before pd_mujoco with no display: {_FIX}"
        return ""
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        else:
            from mujoco.osmesa import GLContext
    except Exception as err:  # ImportError, or the library's own error on a broken install
        BACKEND_PROBLEM = f"mujoco was imported before pd_mujoco with no display and {backend} failed ({err}): {_FIX}"
        return ""
    import mujoco
    from mujoco.rendering.classic import gl_context, renderer

    gl_context.GLContext = mujoco.GLContext = GLContext
    if hasattr(renderer, "GLContext"):
        renderer.GLContext = GLContext
    os.environ["MUJOCO_GL"] = backend
    return backend


def settle_backend() -> str:
    """Settle the off-screen backend (see the module's docstring); return the `MUJOCO_GL` in force.

    Returns "" when no backend could be chosen (then `BACKEND_PROBLEM` says why) or when
    `mujoco` was imported first on a machine with a display (GLFW is kept).
    """
    chosen = os.environ.get("MUJOCO_GL", "")
    if chosen:
        return chosen  # the user's choice
    if "mujoco" in sys.modules and (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return ""  # mujoco chose GLFW, which has a display to draw on
    backend = probe_backend()
    if not backend:
        return ""
    if "mujoco" in sys.modules:
        return _replace_glfw(backend)
    os.environ["MUJOCO_GL"] = backend
    return backend


def offscreen_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A `mujoco.Renderer` (height x width px) on the settled context, or one `RuntimeError`
    saying why not. Call it after `mujoco` is imported (the package's `__init__` does)."""
    import mujoco

    try:
        return mujoco.Renderer(model, height, width)
    except Exception as err:  # the backends fail with assorted ImportError/GLError/OSError/FatalError types
        if BACKEND_PROBLEM:
            raise RuntimeError(f"no off-screen OpenGL backend works: {BACKEND_PROBLEM}") from None
        backend = os.environ.get("MUJOCO_GL", "") or "MUJOCO_GL unset"
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise RuntimeError(
            f"no off-screen OpenGL backend works: {backend} failed ({first}); install Mesa's EGL (libegl1), or {_FIX}"
        ) from None


# --- renderers kept for reuse -------------------------------------------------------------
#: Idle renderers kept at most (a side-by-side video's two panels).
KEEP_IDLE = 2
#: key -> (model, renderer) of the idle ones, least recently kept first.
_idle: OrderedDict[Hashable, tuple[mujoco.MjModel, mujoco.Renderer]] = OrderedDict()
_idle_lock = threading.Lock()
_exit_hook = False


def _pool_key(key: Hashable) -> Hashable:
    """`key` as the pool files it: with EGL a kept renderer's context is current nowhere
    (`_release`), so any thread may take it; other backends' stay with their thread."""
    return key if os.environ.get("MUJOCO_GL") == "egl" else (key, threading.get_ident())


def _release() -> None:
    """Make no EGL context current in this thread (one current in a thread cannot be made
    current in another), so that a kept renderer can be lent to any thread."""
    if os.environ.get("MUJOCO_GL") == "egl":
        from mujoco import egl

        if egl.EGL_DISPLAY is not None:
            none = egl.EGL.EGL_NO_SURFACE
            egl.EGL.eglMakeCurrent(egl.EGL_DISPLAY, none, none, egl.EGL.EGL_NO_CONTEXT)


def lend_renderer(
    key: Hashable, make: Callable[[], tuple[mujoco.MjModel, mujoco.Renderer]]
) -> tuple[mujoco.MjModel, mujoco.Renderer]:
    """(model, renderer) kept idle under `key`, or else `make()`'s. The key must name all
    that makes the two (model, image size, camera framing): a kept pair is reused as is."""
    with _idle_lock:
        kept = _idle.pop(_pool_key(key), None)
    return kept if kept is not None else make()


def keep_renderer(key: Hashable, model: mujoco.MjModel, renderer: mujoco.Renderer) -> None:
    """Take back a lent (model, renderer) for the next `lend_renderer(key, ...)`; closes the
    least recently kept beyond `KEEP_IDLE`, and this one if `key` already has one idle."""
    global _exit_hook
    _release()
    key = _pool_key(key)
    with _idle_lock:
        if not _exit_hook:  # registered after mujoco's own EGL exit hook, so it runs first
            atexit.register(close_idle)
            _exit_hook = True
        spare = [] if key not in _idle else [renderer]
        if not spare:
            _idle[key] = (model, renderer)
        while len(_idle) > KEEP_IDLE:
            spare.append(_idle.popitem(last=False)[1][1])
    for r in spare:
        r.close()


def close_idle() -> None:
    """Close every idle renderer (at exit; a test that needs fresh contexts may call it)."""
    with _idle_lock:
        spare = [r for _, r in _idle.values()]
        _idle.clear()
    for r in spare:
        r.close()


def _forget_after_fork() -> None:
    global _idle_lock
    _idle_lock = threading.Lock()  # a fork may have copied it held
    _idle.clear()  # the parent's contexts: not to be used or freed here


os.register_at_fork(after_in_child=_forget_after_fork)
