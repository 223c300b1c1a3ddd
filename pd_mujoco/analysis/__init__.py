"""Reading trajectories: periodicity classes, bifurcation diagrams and maps, Lyapunov
exponents, Poincare sections, energy audit, Section V metrics, the MuJoCo-vs-exact cross-
validation, plots.

Nonlinear dynamics of the open-loop robot (paper Section IV): stroboscopic Poincare
sections, orbit diagrams and (h, omega) maps, periodicity classification and Lyapunov
exponents, on two sweep engines ("kernel", the compiled numba kernel, and "mujoco", MuJoCo
rollouts).

The sweeps compute their sections and exponents inside the engines, with the one Benettin
step (`pd_mujoco.engines.benettin`) that `lyapunov.benettin` drives for any map. `settle` classifies
block by block until an orbit has settled (the atlas's rules); orbit diagrams and maps use
the fixed-count rule of `classify`.

May import: the base modules, targets, engines, control (data flows params -> targets ->
engines -> control -> analysis / design / atlas -> envs / viz -> cli).
"""

from ..engines.sweeps import Case, SweepOptions, run_kernel, run_mujoco
from .bifurcation import (
    PAPER_RANGES,
    PAPER_WINDOWS,
    SWEEPABLE,
    VARIANTS,
    OrbitDiagram,
    class_windows,
    classify_run,
    diagram_windows,
    engine_variants,
    make_case,
    orbit_diagram,
    parameter_map,
    time_history,
    variant_windows,
)
from .classify import classify_orbit, detect_period

__all__ = [
    "PAPER_RANGES",
    "PAPER_WINDOWS",
    "VARIANTS",
    "SWEEPABLE",
    "OrbitDiagram",
    "class_windows",
    "classify_run",
    "diagram_windows",
    "engine_variants",
    "make_case",
    "orbit_diagram",
    "parameter_map",
    "time_history",
    "variant_windows",
    "classify_orbit",
    "detect_period",
    "Case",
    "SweepOptions",
    "run_kernel",
    "run_mujoco",
]
