"""The gait study (`scripts/optimize_gait.py`): its summary record (`record`), assembled
from a `pd_mujoco.design.study.Study` (`assembly`), its result folder (`files`) and its
results page (`page`)."""

from .record import GaitStudy, best_two

__all__ = ["GaitStudy", "best_two"]
