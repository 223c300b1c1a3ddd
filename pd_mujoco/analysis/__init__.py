"""Nonlinear dynamics of the open-loop robot (paper Section IV): stroboscopic Poincare
sections, orbit diagrams and (h, omega) maps, periodicity classification and Lyapunov
exponents, on two sweep engines (the compiled reference kernel and MuJoCo rollouts)."""

from .bifurcation import (PAPER_RANGES, PAPER_WINDOWS, SWEEPABLE, OrbitDiagram, class_windows, make_case,
                          orbit_diagram, parameter_map, time_history)
from .classify import classify_orbit, detect_period
from .engines import Case, run_mujoco, run_reference
from .lyapunov import benettin
from .poincare import stroboscopic

__all__ = ["PAPER_RANGES", "PAPER_WINDOWS", "time_history", "SWEEPABLE", "OrbitDiagram", "class_windows", "make_case",
           "orbit_diagram", "parameter_map", "classify_orbit", "detect_period", "Case", "run_mujoco", "run_reference",
           "benettin", "stroboscopic"]
