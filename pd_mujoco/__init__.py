"""pd_mujoco: the viscoelastic pendulum-driven locomotion robot, in MuJoCo and as an exact ODE.

Importing the package also registers its Gymnasium ids once `gymnasium` is imported and sets
mediapy up for the bundled ffmpeg once `mediapy` is imported, unless `PD_MUJOCO_MEDIAPY=0`
(`pd_mujoco.registration`).
"""

from .viz._gl import settle_backend as _settle_backend

_settle_backend()  # before model.py imports mujoco (or, if mujoco came first headless, replace its GLFW)

from . import registration as _registration  # noqa: E402
from .assets import model_path, profile_path  # noqa: E402
from .engines.mujoco.model import Robot, build_model  # noqa: E402
from .params import Params  # noqa: E402


def _setup_mediapy() -> None:
    from .viz.media import setup_mediapy

    setup_mediapy()


_registration.install(_setup_mediapy)

__all__ = ["Params", "Robot", "build_model", "model_path", "profile_path"]
