"""Start-up hook of the installed pd_mujoco wheel, and the post-import hooks pd_mujoco uses.

The wheel ships `_pd_mujoco_hooks.pth` beside this module (setup.py writes it), so Python
runs `import _pd_mujoco_hooks` at start-up. That only installs a meta-path finder that waits
for `gymnasium`: once Gymnasium is imported, the pd_mujoco ids are registered, so
`gymnasium.make("pd_mujoco/Locomote-v0")` works with no `import pd_mujoco` (Gymnasium 1.x
reads no plugin entry points). Nothing else is imported at start-up, neither pd_mujoco nor
mujoco nor Gymnasium: the ids name their classes in `pd_mujoco.envs.gymnasium` by string, so
the package is imported only when `gymnasium.make` builds one.

A top-level module rather than part of pd_mujoco because importing anything inside
pd_mujoco runs `pd_mujoco/__init__.py`, which imports mujoco. `pd_mujoco.registration`
re-exports what is defined here.
"""

from __future__ import annotations

import importlib.abc
import sys
from collections.abc import Callable

__all__ = [
    "GYMNASIUM_IDS",
    "GYMNASIUM_ENTRY_POINTS",
    "GYMNASIUM_MAX_EPISODE_STEPS",
    "register_gymnasium_ids",
    "after_import",
    "install",
]

#: Gymnasium id -> its class in `pd_mujoco.envs.gymnasium`.
GYMNASIUM_IDS = {
    "pd_mujoco/Locomote-v0": "LocomoteEnv",
    "pd_mujoco/TrackProfile-v0": "TrackProfileEnv",
    "pd_mujoco/Excite-v0": "ExciteEnv",
}

#: Gymnasium id -> "module:Class" of the envs outside the suite (one step a gait cycle).
GYMNASIUM_ENTRY_POINTS = {"pd_mujoco/TrackSpeed-v0": "pd_mujoco.envs.gymnasium:TrackSpeedEnv"}

#: Gymnasium id -> its episode's steps (`gymnasium.make`'s TimeLimit, `env.spec.max_episode_steps`):
#: the suite's TIME_LIMIT / CONTROL_TIMESTEP (10 s of 5 ms steps), TrackSpeed's default cycles
#: (24, one step a cycle). An env made with a longer time limit needs `max_episode_steps=` too.
GYMNASIUM_MAX_EPISODE_STEPS = {
    "pd_mujoco/Locomote-v0": 2000,
    "pd_mujoco/TrackProfile-v0": 2000,
    "pd_mujoco/Excite-v0": 2000,
    "pd_mujoco/TrackSpeed-v0": 24,
}


def register_gymnasium_ids(gymnasium=None) -> None:
    """Register `GYMNASIUM_IDS` and `GYMNASIUM_ENTRY_POINTS` with Gymnasium (idempotent), each
    with its `GYMNASIUM_MAX_EPISODE_STEPS`;
    `gymnasium` is the module."""
    if gymnasium is None:
        import gymnasium
    for env_id, cls in GYMNASIUM_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                env_id,
                entry_point=f"pd_mujoco.envs.gymnasium:{cls}",
                max_episode_steps=GYMNASIUM_MAX_EPISODE_STEPS[env_id],
            )
    for env_id, entry_point in GYMNASIUM_ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=entry_point, max_episode_steps=GYMNASIUM_MAX_EPISODE_STEPS[env_id])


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


def install() -> None:
    """What the .pth runs at start-up: register the Gymnasium ids once `gymnasium` is imported."""
    after_import("gymnasium", register_gymnasium_ids)
