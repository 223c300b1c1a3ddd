"""pd_mujoco: the viscoelastic pendulum-driven locomotion robot, in MuJoCo and as an exact ODE."""

from ._gl import settle_backend as _settle_backend

_settle_backend()  # MUJOCO_GL must be settled before model.py imports mujoco

from .params import Params  # noqa: E402
from .assets import model_path, profile_path  # noqa: E402
from .model import Robot, build_model  # noqa: E402

__all__ = ["Params", "Robot", "build_model", "model_path", "profile_path"]
