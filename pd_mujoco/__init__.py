"""pd_mujoco: the viscoelastic pendulum-driven locomotion robot, in MuJoCo and as an exact ODE."""

from .params import Params
from .model import Robot, build_model

__all__ = ["Params", "Robot", "build_model"]
