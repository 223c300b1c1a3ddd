"""Nonlinear dynamics of the open-loop robot (paper Section IV): stroboscopic Poincare
sections, orbit diagrams and (h, omega) maps, periodicity classification and Lyapunov
exponents, on two sweep engines (the compiled reference kernel and MuJoCo rollouts)."""

from .bifurcation import (PAPER_RANGES, PAPER_WINDOWS, SWEEPABLE, VARIANTS, OrbitDiagram, class_windows, classify_run,
                          diagram_windows, engine_variants, make_case, orbit_diagram, parameter_map, time_history,
                          variant_windows)
from .classify import classify_orbit, detect_period
from .engines import Case, run_mujoco, run_reference
from .lyapunov import benettin
from .poincare import stroboscopic

__all__ = ["PAPER_RANGES", "PAPER_WINDOWS", "VARIANTS", "SWEEPABLE", "OrbitDiagram", "class_windows", "classify_run", "diagram_windows",
           "engine_variants", "make_case", "orbit_diagram", "parameter_map", "time_history", "variant_windows",
           "classify_orbit", "detect_period", "Case", "run_mujoco", "run_reference", "benettin", "stroboscopic"]
