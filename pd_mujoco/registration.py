"""What `import pd_mujoco` arranges with other packages, without importing them.

- Gymnasium: the suite's tasks are registered as Gymnasium ids (`GYMNASIUM_IDS`) as soon as
  `gymnasium` is imported, before or after pd_mujoco, so that
  `gymnasium.make("pd_mujoco/Locomote-v0")` works as typed after `import pd_mujoco`.
  Gymnasium 1.0 dropped its plugin entry points (1.4 reads no `gymnasium.envs` group), so
  registering on import is its convention (`gymnasium.register_envs(pd_mujoco)` is the
  linter-friendly spelling of that import). Without importing pd_mujoco,
  `gymnasium.make("pd_mujoco:pd_mujoco/Locomote-v0")` imports it first. The ids name
  their classes in `pd_mujoco.gymnasium_env` by string, so nothing is built until `make`.
- mediapy: `pd_mujoco.media.setup_mediapy` runs as soon as `mediapy` is imported, so that
  `mediapy.read_video` and `show_video` work on the package's videos with no ffmpeg
  installed (see `pd_mujoco.media`).

Both are post-import hooks (`after_import`), so `import pd_mujoco` imports neither package
(mediapy takes about 0.5 s to import, Gymnasium about 0.2 s).
"""

from __future__ import annotations

import importlib.abc
import sys
from typing import Callable

__all__ = ["GYMNASIUM_IDS", "register_gymnasium_ids", "after_import", "install"]

#: Gymnasium id -> its class in `pd_mujoco.gymnasium_env`.
GYMNASIUM_IDS = {
    "pd_mujoco/Locomote-v0": "LocomoteEnv",
    "pd_mujoco/TrackProfile-v0": "TrackProfileEnv",
    "pd_mujoco/Excite-v0": "ExciteEnv",
}


def register_gymnasium_ids(gymnasium=None) -> None:
    """Register `GYMNASIUM_IDS` with Gymnasium (idempotent); `gymnasium` is the module."""
    if gymnasium is None:
        import gymnasium
    for env_id, cls in GYMNASIUM_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=f"pd_mujoco.gymnasium_env:{cls}")


class _CallingLoader(importlib.abc.Loader):
    """A module's own loader, then the callbacks waiting for that module."""

    def __init__(self, loader, callbacks):
        self._loader, self._callbacks = loader, callbacks

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        module.__loader__ = self._loader
        self._loader.exec_module(module)
        for callback in self._callbacks:
            callback(module)


class _AfterImportFinder(importlib.abc.MetaPathFinder):
    """Finds nothing itself: for a watched module, wraps the spec the other finders give."""

    def __init__(self):
        self.waiting: dict[str, list[Callable]] = {}

    def find_spec(self, name, path, target=None):
        if name not in self.waiting:
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(name, path, target)
            if spec is not None:
                break
        else:
            return None
        if spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        spec.loader = _CallingLoader(spec.loader, self.waiting.pop(name))
        return spec


_finder = _AfterImportFinder()


def after_import(name: str, callback: Callable) -> None:
    """Call `callback(module)` once top-level module `name` is imported (now, if it is)."""
    if name in sys.modules:
        callback(sys.modules[name])
        return
    _finder.waiting.setdefault(name, []).append(callback)
    if _finder not in sys.meta_path:
        sys.meta_path.insert(0, _finder)


def _setup_mediapy(_module) -> None:
    from .media import setup_mediapy

    setup_mediapy()


def install() -> None:
    """The hooks above (`import pd_mujoco` calls this)."""
    after_import("gymnasium", register_gymnasium_ids)
    after_import("mediapy", _setup_mediapy)
