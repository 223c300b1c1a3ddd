"""What `import pd_mujoco` arranges with other packages, without importing them.

- Gymnasium: the suite's tasks are registered as Gymnasium ids (`GYMNASIUM_IDS`) as soon as
  `gymnasium` is imported, before or after pd_mujoco, so that
  `gymnasium.make("pd_mujoco/Locomote-v0")` works as typed after `import pd_mujoco`.
  Gymnasium 1.0 dropped its plugin entry points (1.4 reads no `gymnasium.envs` group), so
  registering on import is its convention (`gymnasium.register_envs(pd_mujoco)` is the
  linter-friendly spelling of that import). Without importing pd_mujoco,
  `gymnasium.make("pd_mujoco:pd_mujoco/Locomote-v0")` imports it first. The ids name
  their classes in `pd_mujoco.envs.gymnasium` by string, so nothing is built until `make`.
  Each has its episode length (`GYMNASIUM_MAX_EPISODE_STEPS`: 2000 control steps of the
  suite's 10 s episode, 24 cycles of TrackSpeed), so `env.spec.max_episode_steps` is set.
- mediapy: `pd_mujoco.viz.media.setup_mediapy` runs as soon as `mediapy` is imported, so that
  `mediapy.read_video` and `show_video` work on the package's videos with no ffmpeg
  installed (see `pd_mujoco.viz.media`); `PD_MUJOCO_MEDIAPY=0` in the environment opts out
  (mediapy is then left as it is, and `pd_mujoco.viz.media.mediapy_patched` sets it up for
  a block).

Both are post-import hooks (`after_import`, from the top-level `_pd_mujoco_hooks`, whose
.pth in the wheel registers the Gymnasium ids even without `import pd_mujoco`), so
`import pd_mujoco` imports neither package.
"""

from __future__ import annotations

import os
from collections.abc import Callable

from _pd_mujoco_hooks import (
    GYMNASIUM_ENTRY_POINTS,
    GYMNASIUM_IDS,
    GYMNASIUM_MAX_EPISODE_STEPS,
    after_import,
    register_gymnasium_ids,
)

__all__ = [
    "GYMNASIUM_IDS",
    "GYMNASIUM_ENTRY_POINTS",
    "GYMNASIUM_MAX_EPISODE_STEPS",
    "register_gymnasium_ids",
    "after_import",
    "install",
]


def install(setup_mediapy: Callable[[], None]) -> None:
    """The hooks above (`import pd_mujoco` calls this, with
    `pd_mujoco.viz.media.setup_mediapy` imported only when mediapy is: a base module imports
    no wing, so the package hands it in)."""
    after_import("gymnasium", register_gymnasium_ids)
    if os.environ.get("PD_MUJOCO_MEDIAPY", "1") != "0":
        after_import("mediapy", lambda _module: setup_mediapy())
