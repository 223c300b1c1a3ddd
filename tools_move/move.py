#!/usr/bin/env python3
"""The one-house move of issue 21, as a re-runnable script.

Run at the root of a pd_mujoco checkout (clean work tree recommended):

    python tools_move/move.py            # plan + apply (git mv, rewrite, shims, inits)
    python tools_move/move.py --dry-run  # print the plan and what it cannot place

What it does (mechanical, idempotent: a second run changes nothing):
  1. `git mv` every flat module to its wing (MOVES below); splits the modules of SPLITS by
     their top-level definitions (AST) into a package whose __init__ re-exports the public
     names; moves single definitions between modules (NAME_MOVES); moves every
     scripts/<cmd>.py into pd_mujoco/cli/<cmd>.py and leaves a thin scripts/<cmd>.py.
  2. Rewrites every import (relative and absolute, module level and function level) in
     pd_mujoco/, scripts/, tests/, benchmarks/ through the AST, and every dotted reference
     `pd_mujoco.x.y` / path `pd_mujoco/x.py` in Python strings, comments, Markdown, YAML,
     TOML, notebooks and CITATION files (mkdocs `:::` identifiers included).
  3. Writes each wing's __init__.py docstring (job + what it may import), a deprecation shim
     at each old module path (the shim replaces itself in sys.modules by the new module, so
     `pd_mujoco.reference is pd_mujoco.engines.exact`, monkeypatching through the old name
     works, and `from pd_mujoco import suite` still works), and the pyproject packages list
     and entry points.
Anything it does not know where to put (a new module, a new top-level definition of a split
module) is printed; place it with a one-line edit of the tables below and run again.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import subprocess
import sys
import textwrap
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

PKG = "pd_mujoco"
SHIM_MARK = "# one-house shim: written by tools_move/move.py"
INIT_MARK = "# one-house wing: written by tools_move/move.py"
LINE = 120

# ----------------------------------------------------------------------------------------
# The tables: edit these when a new module appears.
# ----------------------------------------------------------------------------------------

#: old module -> new module (plain moves: the file keeps its content; split modules: SPLITS).
MOVES = {
    "pd_mujoco.excitation": "pd_mujoco.targets.excitation",
    "pd_mujoco.profile": "pd_mujoco.targets.eq8",
    "pd_mujoco.reference": "pd_mujoco.engines.exact",
    "pd_mujoco.model": "pd_mujoco.engines.mujoco.model",
    "pd_mujoco.simulate": "pd_mujoco.engines.mujoco.run",
    "pd_mujoco.analysis.engines": "pd_mujoco.engines.sweeps",
    "pd_mujoco.energy": "pd_mujoco.analysis.energy",
    "pd_mujoco.metrics": "pd_mujoco.analysis.metrics",
    "pd_mujoco.crossval": "pd_mujoco.analysis.crossval",
    "pd_mujoco.gymnasium_env": "pd_mujoco.envs.gymnasium",
    "pd_mujoco.render": "pd_mujoco.viz.render",
    "pd_mujoco._gl": "pd_mujoco.viz._gl",
    "pd_mujoco.media": "pd_mujoco.viz.media",
}

#: modules that stay where they are.
STAY = {
    "pd_mujoco", "pd_mujoco.params", "pd_mujoco.checks", "pd_mujoco.trajectory", "pd_mujoco.runs",
    "pd_mujoco.executor", "pd_mujoco.assets", "pd_mujoco.control",
    "pd_mujoco.analysis", "pd_mujoco.analysis.classify", "pd_mujoco.analysis.bifurcation",
    "pd_mujoco.analysis.lyapunov", "pd_mujoco.analysis.poincare", "pd_mujoco.analysis.plots",
    "pd_mujoco.scripts", "pd_mujoco.analysis.settle", "pd_mujoco.provenance", "pd_mujoco.registration",
    "pd_mujoco.report",
}


@dataclass
class Split:
    """A module split by top-level definitions into the parts of a package of the same name.

    parts: part module -> (docstring, names). A definition not named anywhere goes to the
    part of the definition above it (printed). Parts whose imports would form a cycle are
    merged (printed)."""

    parts: dict[str, tuple[str, list[str]]]
    face_doc: str = ""
    #: None: the parts form a package named like the module, its __init__ re-exporting them.
    #: A part name: the parts are sibling modules; this one keeps the module's docstring and
    #: the old path becomes a shim re-exporting the public names of all parts.
    main: str | None = None


SPLITS = {
    "pd_mujoco.atlas": Split(
        face_doc="The (h, omega, rho, nu) atlas: a grid spec, its computation on Dask, a Zarr store, plots.",
        parts={
            "pd_mujoco.atlas.spec": (
                "The atlas grid: axes, fixed values, chunks (AtlasSpec), parsed from NAME=VALUE text.",
                ["NUMERIC_AXES", "CATEGORICAL_AXES", "AXES", "DEFAULTS", "START_BOX", "DEFAULT_CHUNK_POINTS",
                 "LABELS", "SECTION_SAMPLES", "_FORMAT", "parse_axis", "parse_fixed", "AtlasSpec"]),
            "pd_mujoco.atlas.compute": (
                "Computing atlas points: one chunk of grid points on the compiled kernel, attractors, "
                "labels, and the check of the kernel against the exact engine.",
                ["warm_kernel", "_chunk_points", "_same_attractor", "_attractors", "_settle_runs", "_COLS",
                 "compute_chunk", "_exact_advance", "engine_check"]),
            "pd_mujoco.atlas.store": (
                "The atlas Zarr store: create, resume, write chunks, verify, read labels and slices.",
                ["_VAR_ATTRS", "SETTLE_VARIABLES", "_AXIS_ATTRS", "_versions", "_template", "open_atlas",
                 "_stored_spec", "_check_resume", "_create", "_CHUNKED", "_verified_chunks", "check_intact",
                 "_write_chunk", "claim_store", "check_store", "run_atlas", "_compute", "_chunk_size",
                 "point_labels", "liftoff_shares", "atlas_info", "select_slice", "_fmt"]),
            "pd_mujoco.atlas.plots": (
                "Atlas figures: a 2-D slice of labels and the class shares.",
                ["_SYMBOLS", "_CLASS_COLOURS", "_PERIOD_COLOURS", "_edges", "slice_title", "plot_slice",
                 "plot_shares"]),
        }),
    "pd_mujoco.cli": Split(
        face_doc="The commands' shared door: argument grammar, exit policy, result folders; one module per command.",
        parts={
            "pd_mujoco.cli.parsing": (
                "The flag grammar the commands share: one-line argument errors, NAME=VALUE lists, "
                "parameter and contact overrides.",
                ["CONTACT_FIELDS", "OneLineParser", "name_values", "param_overrides", "contact_settings",
                 "json_text", "_strict"]),
            "pd_mujoco.cli.exits": (
                "How every command ends: exit statuses, one-line errors and warnings, progress lines, Ctrl-C "
                "and SIGTERM, run_main.",
                ["EXIT_USAGE", "_one_line", "warn", "_LogLines", "progress_bar", "_interrupted_line", "run_main",
                 "_catch_interrupts", "_interrupted"]),
            "pd_mujoco.folders": (
                "Result folders and files: claimed (locked, marked as ours) before a run, staged and put in "
                "place whole, without a Ctrl-C in between; `--force` reaches only our own result folders.",
                ["MARKER", "_written", "_claims", "note_written", "_interrupts", "_no_interrupt", "FolderClaim",
                 "_release_all", "_lock", "is_result_folder", "_refuse_precious", "claim_folder", "claim_file",
                 "_recover", "staged_folder", "write_marker", "put_in_place"]),
        }),
}

SPLITS.update({
    "pd_mujoco.gait": Split(
        main="pd_mujoco.targets.gait",
        parts={
            "pd_mujoco.targets.gait": ("", [
                "DESIGNS", "FAMILIES", "EQ8_FIELDS", "EQ8_BOUNDS", "THETA0_MIN", "SPLINE_PERIOD_BOUNDS",
                "SPLINE_KNOT_BOUNDS", "DEFAULT_KNOTS", "check_kind", "design_params", "holding_torque", "_number",
                "Gait"]),
            "pd_mujoco.targets.curves": (
                "A gait's curve as a compiled table: Eq. 8 pieces or a periodic spline as rows of numbers, "
                "and its angle, velocity and acceleration at a time, evaluated in numba.",
                ["FAMILY_EQ8", "TABLE_FAMILY", "_E_P", "_S_K", "eq8_table", "spline_table", "n_pieces", "piece_bounds",
                 "piece_point", "curve_point", "_curve_many", "time_scaled"]),
        }),
    "pd_mujoco.analysis.kernel": Split(
        main="pd_mujoco.engines.kernel",
        parts={
            "pd_mujoco.engines.kernel": ("", [
                "PAR_LAMBDA", "NPAR", "FORCING_MOTOR_ANGLE", "_MAX_EVENTS", "_forcing", "_accel_forced", "_accel",
                "_rk4_forced", "_rk4_forced_from", "_rk4", "_event_forced", "_event", "_decide", "_accept", "_step",
                "_step_forced", "_set_mode", "_init_mode", "_fix_twin_mode", "schedule_params", "accel"]),
            "pd_mujoco.engines.kernel_runs": (
                "Runs of the compiled kernel: batches of independent runs in parallel (numba prange) with their "
                "stroboscopic section, least normal force and Benettin exponent, block-wise continuation of "
                "runs, and a sampled history of one run.",
                ["_renormalise", "_run_one", "_run_batch_parallel", "run_batch", "_run_block_one",
                 "_run_blocks_parallel", "run_blocks", "_history", "simulate_history", "set_threads"]),
        }),
    "pd_mujoco.gait_eval": Split(
        main="pd_mujoco.design.gait_eval",
        parts={
            "pd_mujoco.design.gait_eval": ("", [
                "DEFAULT_GRID", "DEFAULT_STEPS", "FROM_REST_CYCLES", "mechanics", "GaitResult", "_result",
                "_check_cycles", "evaluate_table", "_series", "evaluate"]),
            "pd_mujoco.design.cycles": (
                "One gait cycle of a prescribed angle on the compiled kernel, in numba: the cycle with its "
                "stick-slip switches (located by regula falsi), its steady state, reduced to one record row.",
                ["VELOCITY_TOL", "MAX_CYCLES", "_R_DIST", "_NR", "_NF", "_MAX_PASSES", "_point", "_slip_state",
                 "_anchor", "_g", "_at_rest", "_switch", "_stop_gain", "_record", "_root", "prescribed_cycle",
                 "_fold", "_start_extremes", "prescribed_steady"]),
            "pd_mujoco.design.series_cycles": (
                "The series-elastic drive's cycle on the compiled kernel, in numba: a grid split at the "
                "schedule's pieces with half-step error control, the settled cycle, the cycle map's Jacobian.",
                ["SERIES_MAX_DTAU", "SERIES_STEP_TOL", "SERIES_DISTANCE_FLOOR", "SERIES_MAX_STEPS",
                 "SERIES_MIN_PER_PIECE", "_JACOBIAN_STEP", "schedule_grid", "_hermite_max", "_hermite_absmax",
                 "_parabola_min", "series_cycle", "series_steady", "series_map", "series_evaluate"]),
        }),
    "pd_mujoco.optimize": Split(
        main="pd_mujoco.design.optimize",
        parts={
            "pd_mujoco.design.problem": (
                "The gait design problem: a unit-box vector to a gait, its assessment against the torque bound "
                "and the feasibility rules (from rest through the settled cycle), its fitness.",
                ["MIN_NORMAL_FRACTION", "MUJOCO_CHECK_CYCLES", "MUJOCO_CHECK_TOLERANCE", "SATURATION_TOLERANCE",
                 "TORQUE_SLACK", "OPT_MAX_CYCLES", "SETTLE_CYCLES", "OBJECTIVES", "FROM_REST_CYCLES", "RULES",
                 "START_PERIODS", "CONVERGED_TOLERANCE", "MU_FACTORS", "ROBUST_MU_FACTORS", "DEFAULT_BUDGET",
                 "SERVO_SPEED", "SERVO_ACCEL", "CONSTRAINT_NAMES", "check_bound", "_optional_positive",
                 "Assessment", "GaitProblem"]),
            "pd_mujoco.design.optimize": ("", [
                "warm_evaluator", "_assess_many", "Evaluations", "Search", "_search", "_Budgeted",
                "START_AMPLITUDES", "start_points", "run_searches", "OptimumReport", "_check_run", "search_jobs",
                "combine", "maximize_speed", "speed_cot_front"]),
            "pd_mujoco.design.mujoco_check": (
                "An optimised gait re-run in MuJoCo's closed loop from rest, with the torque bound as the "
                "actuator's ctrlrange: distance, peak torque and the agreement with the evaluator.",
                ["MujocoCheck", "rest_state", "_per_cycle", "mujoco_check"]),
        }),
    "pd_mujoco.gait_study": Split(
        main="pd_mujoco.design.study",
        parts={
            "pd_mujoco.design.study": ("", [
                "BINDING", "BINDING_DEFAULT", "gait_file_name", "Level", "Study", "_budget", "run_study",
                "_finite", "binding", "claims", "_best", "_searches", "summary", "_front_rows", "_row",
                "_envelope", "EQUAL_COST_LEVELS", "_at_equal_cost"]),
            "pd_mujoco.design.study_files": (
                "A design study written to its folder: summary.json, the gait files, the front table, the "
                "figures of the speed / cost-of-transport front and of the optimal gaits.",
                ["_COLOURS", "_plot_front", "_plot_gaits", "write_study"]),
        }),
    "pd_mujoco.suite": Split(
        main="pd_mujoco.envs.suite",
        parts={
            "pd_mujoco.envs.suite": ("", ["CONTROL_TIMESTEP", "TIME_LIMIT", "_RobotTask", "_TorqueTask",
                                          "_ProgressReward", "_ProgressTask", "Locomote", "Excite",
                                          "TrackProfile", "TrackingPolicy", "TASKS", "load"]),
            "pd_mujoco.envs.physics": (
                "The suite's Physics: dm_control's mujoco.Physics of the robot with its named readings "
                "(pendulum angle, base position, normal force, stick) and the built model's settings.",
                ["Physics"]),
        }),
})

#: single top-level definitions moved between modules: (old module, name) -> new module.
#: (State lives with the record types, so the exact ODE does not import mujoco.)
NAME_MOVES = {("pd_mujoco.model", "State"): "pd_mujoco.trajectory",
              ("pd_mujoco.analysis.settle", "Block"): "pd_mujoco.engines.sweeps"}
#: names a module only re-exports, imported from their home instead: (module, name) -> home.
REDIRECTS = {("pd_mujoco.model", "SYSTEMS"): "pd_mujoco.params"}

#: every scripts/<cmd>.py moves to pd_mujoco/cli/<cmd>.py; scripts/<cmd>.py becomes thin.
SCRIPTS_TO = "pd_mujoco.cli"

#: wing -> (job, what it may import). Order = the flow of data.
WINGS = OrderedDict([
    ("pd_mujoco.targets", ("What the pendulum or the motor must follow: the Section IV excitation, the Eq. 8 "
                           "profile, optimised gaits.",
                           "the base modules (params, checks, trajectory, assets)")),
    ("pd_mujoco.engines", ("The engines that turn parameters and inputs into a Trajectory: exact (the "
                           "stick-slip reference ODE), kernel (the compiled numba integrator), mujoco "
                           "(the MJCF model and its rollouts), sweeps (many runs of the kernel or MuJoCo).",
                           "the base modules and targets")),
    ("pd_mujoco.engines.mujoco", ("The MuJoCo engine: the MJCF model built from Params (model) and its "
                                  "rollouts into a Trajectory (run).",
                                  "the base modules and targets")),
    ("pd_mujoco.analysis", ("Reading trajectories: periodicity classes, bifurcation diagrams and maps, "
                            "Lyapunov exponents, Poincare sections, energy audit, Section V metrics, the "
                            "MuJoCo-vs-exact cross-validation, plots.",
                            "the base modules, targets, engines, control")),
    ("pd_mujoco.design", ("Gait design: the fast gait evaluator, the optimisers, the design study.",
                          "the base modules, targets, engines, control, analysis")),
    ("pd_mujoco.atlas", ("", "the base modules, targets, engines, control, analysis")),
    ("pd_mujoco.envs", ("Environments: the dm_control suite tasks and their Gymnasium wrappers.",
                        "the base modules, targets, engines, control, analysis")),
    ("pd_mujoco.viz", ("Pictures and video: the MuJoCo renderer, the OpenGL backend choice, mp4 writing.",
                       "the base modules, targets, engines, control, analysis")),
    ("pd_mujoco.cli", ("", "everything")),
])
FLOW = "params -> targets -> engines -> control -> analysis / design / atlas -> envs / viz -> cli"

#: exact text edits that the generic rules cannot express: (path, old, new).
SPECIAL_EDITS = [
    ("tests/test_packaging.py", 'entry.startswith("pd_mujoco.scripts.")', 'entry.startswith("pd_mujoco.cli.")'),
    ("tests/test_packaging.py", "command -> module under pd_mujoco.scripts", "command -> module under pd_mujoco.cli"),
]

TEXT_SUFFIXES = {".md", ".toml", ".yml", ".yaml", ".ipynb", ".cff", ".cfg", ".txt", ".rst"}
TEXT_SKIP_NAMES = {"CHANGELOG.md"}  # history is not rewritten
TEXT_SKIP_DIRS = {".git", ".venv", "build", "dist", "tools_move", "__pycache__", "node_modules", ".pytest_cache"}


# ----------------------------------------------------------------------------------------
# Module names and paths
# ----------------------------------------------------------------------------------------

def mod_to_path(mod: str, is_pkg: bool = False) -> Path:
    parts = mod.split(".")
    if parts[:2] == [PKG, "scripts"]:
        base = Path("scripts", *parts[2:])
    else:
        base = Path(*parts)
    return base / "__init__.py" if is_pkg else base.with_suffix(".py")


def path_to_mod(path: Path) -> tuple[str, bool] | None:
    parts = list(path.with_suffix("").parts)
    if parts[0] == "scripts":
        parts = [PKG, *parts]
    elif parts[0] != PKG:
        return None
    if parts[-1] == "__init__":
        return ".".join(parts[:-1]), True
    return ".".join(parts), False


def is_shim(path: Path) -> bool:
    return path.exists() and SHIM_MARK in path.read_text()


def relative(target: str, ctx_mod: str, ctx_pkg: bool) -> str:
    """`target` (absolute) written relative to the module ctx_mod: '..engines.kernel'."""
    here = ctx_mod.split(".") if ctx_pkg else ctx_mod.split(".")[:-1]
    there = target.split(".")
    common = 0
    while common < min(len(here), len(there)) and here[common] == there[common]:
        common += 1
    if common == 0:
        return target
    return "." * (len(here) - common + 1) + ".".join(there[common:])


def resolve(module: str | None, level: int, ctx_mod: str | None, ctx_pkg: bool) -> str | None:
    if level == 0:
        return module
    if ctx_mod is None:
        return None
    here = ctx_mod.split(".") if ctx_pkg else ctx_mod.split(".")[:-1]
    if level - 1 > len(here):
        return None
    base = here[: len(here) - (level - 1)]
    return ".".join(base + ([module] if module else []))


# ----------------------------------------------------------------------------------------
# The plan
# ----------------------------------------------------------------------------------------

@dataclass
class Plan:
    modmap: dict[str, str] = field(default_factory=dict)        # old module -> new module
    index: dict[str, dict[str, str]] = field(default_factory=dict)  # split module -> name -> part
    notes: list[str] = field(default_factory=list)
    unplaced: list[str] = field(default_factory=list)

    def target_of_name(self, base: str, name: str) -> str | None:
        """Where `from base import name` must import name from now (None: unchanged)."""
        for table in (NAME_MOVES, REDIRECTS):
            for (m, n), home in table.items():
                if n == name and (base == m or base == self.modmap.get(m)):
                    return home
        if base in self.index and name in self.index[base]:
            return self.index[base][name]
        if base in self.modmap:
            return self.modmap[base]
        return None

    def module_target(self, full: str) -> str | None:
        return self.modmap.get(full)


def shim_targets() -> dict[str, str]:
    """old module -> new module of every shim move.py writes."""
    return {**MOVES, **{m: sp.main for m, sp in SPLITS.items() if sp.main}}


def top_level_names(node: ast.stmt) -> list[str]:
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return [node.name]
    out: list[str] = []
    targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
        node, (ast.AnnAssign, ast.AugAssign)) else []
    for t in targets:
        for n in ast.walk(t):
            if isinstance(n, ast.Name):
                out.append(n.id)
    return out


def is_header(node: ast.stmt) -> bool:
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        return True
    if isinstance(node, (ast.If, ast.Try)):
        body = list(node.body) + list(getattr(node, "orelse", [])) + [s for h in getattr(node, "handlers", [])
                                                                      for s in h.body]
        return all(isinstance(s, (ast.Import, ast.ImportFrom, ast.Pass)) for s in body)
    return False


def split_assignment(src: str, mod: str, split: Split, plan: Plan) -> dict[str, str]:
    """name -> part for every top-level definition of a module to split (cycle-merged)."""
    tree = ast.parse(src)
    known = {n: p for p, (_, names) in split.parts.items() for n in names}
    first_part = next(iter(split.parts))
    assign: dict[str, str] = {}
    current = first_part
    for i, node in enumerate(tree.body):
        if is_header(node) or (i == 0 and ast.get_docstring(tree)):
            continue
        names = top_level_names(node)
        if names == ["__all__"]:
            continue
        hit = next((known[n] for n in names if n in known), None)
        if hit is None:
            plan.notes.append(f"{mod}: {names or ast.unparse(node)[:40]!s} not in the split table; "
                              f"placed with the definition above it in {current}")
            hit = current
        current = hit
        for n in names:
            assign[n] = hit
    return assign


def merge_cycles(src: str, assign: dict[str, str], mod: str, plan: Plan, main: str | None = None) -> dict[str, str]:
    """Merge parts whose module-level imports of each other would form a cycle."""
    while True:
        deps = part_deps(src, assign)
        cyc = find_cycle(deps)
        if not cyc:
            return assign
        keep = main if main in cyc else sorted(cyc)[0]
        plan.notes.append(f"{mod}: parts {sorted(cyc)} use each other; merged into {keep}")
        assign = {n: (keep if p in cyc else p) for n, p in assign.items()}


def part_deps(src: str, assign: dict[str, str]) -> dict[str, set[str]]:
    tree = ast.parse(src)
    deps: dict[str, set[str]] = {p: set() for p in assign.values()}
    for node in tree.body:
        names = top_level_names(node)
        part = next((assign[n] for n in names if n in assign), None)
        if part is None:
            continue
        for n in used_names(node):
            q = assign.get(n)
            if q and q != part:
                deps[part].add(q)
    return deps


def find_cycle(deps: dict[str, set[str]]) -> set[str] | None:
    """One strongly connected component of size > 1 (Tarjan), or None."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in deps.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(comp)

    for v in list(deps):
        if v not in index:
            visit(v)
    return found[0] if found else None


def used_names(node: ast.AST) -> set[str]:
    out = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Name):
            out.add(n.id)
        elif isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value.isidentifier():
            out.add(n.value)  # __all__ entries, string annotations of one name
    return out


def index_existing_split_at(root: Path, split: Split) -> dict[str, str]:
    """On a re-run: name -> part from the parts already written."""
    out = {}
    for part in split.parts:
        p = root / mod_to_path(part)
        if not p.exists():
            continue
        for node in ast.parse(p.read_text()).body:
            if not is_header(node):
                for n in top_level_names(node):
                    if n != "__all__":
                        out[n] = part
    return out


def discover(root: Path) -> list[tuple[str, bool]]:
    mods = []
    for p in sorted((root / PKG).rglob("*.py")):
        if "__pycache__" in p.parts:
            continue
        rel = p.relative_to(root)
        m = path_to_mod(rel)
        if m:
            mods.append(m)
    return mods


def make_plan(root: Path) -> Plan:
    plan = Plan()
    plan.modmap.update(MOVES)
    plan.modmap.update({m: sp.main for m, sp in SPLITS.items() if sp.main})
    cli_parts = SPLITS.get(SCRIPTS_TO, Split({})).parts
    cmds = [s.stem for s in (root / "scripts").glob("*.py")]
    cmds += [p.stem for p in (root / SCRIPTS_TO.replace(".", "/")).glob("*.py") if f"{SCRIPTS_TO}.{p.stem}" not in cli_parts]
    for stem in sorted(set(cmds) - {"__init__"}):
        plan.modmap[f"{PKG}.scripts.{stem}"] = f"{SCRIPTS_TO}.{stem}"
    for mod, split in SPLITS.items():
        old = root / mod_to_path(mod)
        if old.exists() and not is_shim(old):
            src = old.read_text()
            assign = split_assignment(src, mod, split, plan)
            assign = merge_cycles(src, assign, mod, plan, split.main)
        else:
            assign = {n: p for n, p in index_existing_split_at(root, split).items()}
        plan.index[mod] = assign
    new_mods = set(MOVES.values()) | set(plan.modmap.values()) | {p for s in SPLITS.values() for p in s.parts}
    wing_inits = set(WINGS) | set(SPLITS)
    for mod, is_pkg in discover(root):
        path = root / mod_to_path(mod, is_pkg)
        if is_shim(path) or mod in STAY or mod in MOVES or mod in SPLITS or mod in new_mods or mod in wing_inits:
            continue
        plan.unplaced.append(mod)
    return plan


# ----------------------------------------------------------------------------------------
# Rewriting
# ----------------------------------------------------------------------------------------

def _line_offsets(text: str) -> list[int]:
    offs = [0]
    for line in text.splitlines(keepends=True):
        offs.append(offs[-1] + len(line))
    return offs


def _render_from(module: str, names: list[tuple[str, str | None]], indent: str) -> str:
    items = [n if a is None else f"{n} as {a}" for n, a in names]
    one = f"from {module} import {', '.join(items)}"
    if len(indent) + len(one) <= LINE:
        return one
    head = f"from {module} import ("
    lines, cur = [], head
    pad = " " * len(head)
    for i, it in enumerate(items):
        piece = it + (", " if i < len(items) - 1 else ")")
        if len(indent) + len(cur) + len(piece.rstrip()) > LINE and cur.strip() not in ("", head.strip()):
            lines.append(cur.rstrip())
            cur = pad
        cur += piece
    lines.append(cur)
    return ("\n" + indent).join(lines)


def rewrite_imports(text: str, plan: Plan, old_ctx: tuple[str, bool] | None,
                    new_ctx: tuple[str, bool] | None) -> str:
    """Every import of a moved module or name rewritten; relative imports recomputed."""
    tree = ast.parse(text)
    offs = _line_offsets(text)
    edits: list[tuple[int, int, str]] = []
    old_mod, old_pkg = old_ctx if old_ctx else (None, False)
    new_mod, new_pkg = new_ctx if new_ctx else (None, False)
    for node in ast.walk(tree):
        start = end = None
        if isinstance(node, ast.ImportFrom):
            base = resolve(node.module, node.level, old_mod, old_pkg)
            if base is None or not (base == PKG or base.startswith(PKG + ".")):
                continue
            groups: OrderedDict[str, list[tuple[str, str | None]]] = OrderedDict()
            for a in node.names:
                full = f"{base}.{a.name}"
                tgt_mod = plan.module_target(full)
                if tgt_mod is not None and not (full in SPLITS and SPLITS[full].main is None):  # `from pkg import mod`
                    parent, last = tgt_mod.rsplit(".", 1)
                    groups.setdefault(parent, []).append((last, a.asname or (a.name if last != a.name else None)))
                    continue
                tgt = plan.target_of_name(base, a.name) or base
                groups.setdefault(tgt, []).append((a.name, a.asname))
            relative_out = node.level > 0 and new_mod is not None
            rendered = OrderedDict()
            for tgt, names in groups.items():
                rendered[relative(tgt, new_mod, new_pkg) if relative_out else tgt] = names
            orig_names = [(a.name, a.asname) for a in node.names]
            orig_mod = "." * node.level + (node.module or "")
            if len(rendered) == 1 and next(iter(rendered.values())) == orig_names:
                newmod = next(iter(rendered))
                if newmod == orig_mod:
                    continue
                start = offs[node.lineno - 1] + node.col_offset
                end = offs[node.end_lineno - 1] + node.end_col_offset
                seg = text[start:end]
                seg2 = re.sub(r"^from\s+" + re.escape(orig_mod) + r"\s+import", f"from {newmod} import", seg, count=1)
                edits.append((start, end, seg2))
                continue
            indent = " " * node.col_offset
            new = ("\n" + indent).join(_render_from(m, n, indent) for m, n in rendered.items())
            start = offs[node.lineno - 1] + node.col_offset
            end = offs[node.end_lineno - 1] + node.end_col_offset
            edits.append((start, end, new))
        elif isinstance(node, ast.Import):
            changed = False
            items = []
            for a in node.names:
                name = a.name
                new = map_dotted(name, plan)
                if new != name:
                    changed = True
                items.append(new if a.asname is None else f"{new} as {a.asname}")
            if changed:
                start = offs[node.lineno - 1] + node.col_offset
                end = offs[node.end_lineno - 1] + node.end_col_offset
                edits.append((start, end, "import " + ", ".join(items)))
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    return text


def map_dotted(dotted: str, plan: Plan) -> str:
    """pd_mujoco.x.y.z with its longest old-module prefix mapped (names moved too)."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        prefix = ".".join(parts[:i])
        rest = parts[i:]
        if prefix in SPLITS:
            if rest and rest[0] in plan.index.get(prefix, {}):
                return ".".join([plan.index[prefix][rest[0]], *rest])
            if SPLITS[prefix].main is None:
                return dotted
        if prefix in plan.modmap:
            if rest:
                home = plan.target_of_name(prefix, rest[0])
                if home and home != plan.modmap[prefix]:
                    return ".".join([home, *rest])
            return ".".join([plan.modmap[prefix], *rest])
    return dotted


_DOTTED = re.compile(r"(?<![\w.])pd_mujoco(?:\.\w+)+")
_PATH = re.compile(r"(?<![\w/.])pd_mujoco((?:/\w+)+)\.py\b")


def _rewrite_code(code: str, plan: Plan) -> str:
    try:
        return rewrite_imports(code, plan, None, None)
    except SyntaxError:  # a block with a prompt or an ellipsis: left to the dotted rewrite
        return code


def rewrite_code_blocks(text: str, suffix: str, plan: Plan) -> str:
    """The imports of Markdown ```python blocks and of notebook code cells, rewritten like
    the package's (so the docs show the new homes, not the deprecated shims)."""
    if suffix == ".md":
        return re.sub(r"(```python\n)(.*?)(```)", lambda m: m.group(1) + _rewrite_code(m.group(2), plan) + m.group(3),
                      text, flags=re.S)
    if suffix == ".ipynb":
        nb = json.loads(text)
        changed = False
        for cell in nb.get("cells", []):
            if cell.get("cell_type") != "code":
                continue
            src = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
            new = _rewrite_code(src, plan)
            if new != src:
                changed = True
                cell["source"] = new.splitlines(keepends=True) if isinstance(cell["source"], list) else new
        if changed:
            return json.dumps(nb, indent=1, ensure_ascii=False) + "\n"
    return text


def rewrite_text(text: str, plan: Plan) -> str:
    text = _DOTTED.sub(lambda m: map_dotted(m.group(0), plan), text)

    def path_sub(m: re.Match) -> str:
        mod = "pd_mujoco" + m.group(1).replace("/", ".")
        new = plan.modmap.get(mod)
        if new is None:
            return m.group(0)
        return str(mod_to_path(new)).replace("\\", "/")

    return _PATH.sub(path_sub, text)


# ----------------------------------------------------------------------------------------
# Splitting and moving definitions
# ----------------------------------------------------------------------------------------

def node_span(node: ast.stmt, lines: list[str]) -> tuple[int, int]:
    """0-based [start, end) line span of a top-level node with its decorators and the comment
    block right above it."""
    start = min([node.lineno] + [d.lineno for d in getattr(node, "decorator_list", [])]) - 1
    while start > 0 and lines[start - 1].lstrip().startswith("#"):
        start -= 1
    return start, node.end_lineno


def prune_header(header: list[ast.stmt], used: set[str], src: str | None = None) -> list[str]:
    """The header statements that bind a used name (only those names), with a blank line
    where the original had one between import groups."""
    out: list[str] = []
    prev_group = None
    for node in header:
        if isinstance(node, ast.ImportFrom) and node.module == "__future__":
            text = ast.unparse(node)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            keep = [a for a in node.names if (a.asname or a.name.split(".")[0]) in used]
            if not keep:
                continue
            if len(keep) == len(node.names) and src is not None:
                text = ast.get_source_segment(src, node)
            else:
                node2 = type(node)(**{**{f: getattr(node, f) for f in node._fields}, "names": keep})
                text = _render_from("." * node2.level + (node2.module or ""),
                                    [(a.name, a.asname) for a in keep], "") if isinstance(node2, ast.ImportFrom) \
                    else ast.unparse(node2)
        else:
            bound = {a.asname or a.name.split(".")[0] for n in ast.walk(node)
                     if isinstance(n, (ast.Import, ast.ImportFrom)) for a in n.names}
            if not bound & used:
                continue
            text = ast.get_source_segment(src, node) if src is not None else ast.unparse(node)
        group = import_group(node)
        if out and group != prev_group:
            out.append("")
        out.append(text)
        prev_group = group
    return out


def import_group(node: ast.stmt) -> int:
    """0 __future__, 1 standard library, 2 third party, 3 this package (the isort groups)."""
    first = next((n for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom))), None)
    if first is None:
        return 2
    if isinstance(first, ast.ImportFrom):
        if first.module == "__future__":
            return 0
        if first.level or (first.module or "").startswith(PKG):
            return 3
        top = (first.module or "").split(".")[0]
    else:
        top = first.names[0].name.split(".")[0]
        if top == PKG:
            return 3
    return 1 if top in sys.stdlib_module_names else 2


def split_module(src: str, mod: str, split: Split, assign: dict[str, str], plan: Plan) -> dict[str, str]:
    """Part module -> text (imports still relative to the old module: rewrite afterwards),
    plus the face (__init__) text under the key `mod`. Sibling imports are absolute."""
    tree = ast.parse(src)
    lines = src.splitlines(keepends=True)
    header = [n for n in tree.body if is_header(n)]
    doc = ast.get_docstring(tree) or ""
    all_names: list[str] | None = None
    bodies: dict[str, list[ast.stmt]] = OrderedDict((p, []) for p in split.parts)
    for node in tree.body:
        if is_header(node) or (node is tree.body[0] and doc):
            continue
        names = top_level_names(node)
        if names == ["__all__"]:
            all_names = list(ast.literal_eval(node.value))
            continue
        part = next((assign[n] for n in names if n in assign), None) or next(iter(split.parts))
        bodies.setdefault(part, []).append(node)
    out = {}
    public = {}
    for part, nodes in bodies.items():
        if not nodes:
            continue
        used = set().union(*(used_names(n) for n in nodes))
        defined = {n for node in nodes for n in top_level_names(node)}
        siblings: OrderedDict[str, list[str]] = OrderedDict()
        for name in sorted(used - defined):
            q = assign.get(name)
            if q and q != part:
                siblings.setdefault(q, []).append(name)
        part_all = [n for n in (all_names or []) if assign.get(n) == part]
        if split.main and part != split.main:  # a new sibling module: its public definitions
            part_all += [n for node in nodes for n in top_level_names(node)
                         if not n.startswith("_") and n not in part_all]
        if all_names is None:
            part_all = [n for node in nodes for n in top_level_names(node) if not n.startswith("_")]
        public[part] = part_all
        part_doc = split.parts[part][0] if part in split.parts else ""
        if part == split.main and not part_doc:
            part_doc = doc
        chunks = [f'"""{_wrap(part_doc) if part_doc != doc else doc}"""', ""]
        head = prune_header(header, used, src)
        chunks += head
        local_last = bool(head) and head[-1].lstrip().startswith("from .") or "from pd_mujoco" in (head or [""])[-1]
        chunks += (["#<<SIBLINGS>>", ""] if local_last or not siblings else ["", "#<<SIBLINGS>>", ""])
        chunks.append("__all__ = [" + ", ".join(f'"{n}"' for n in part_all) + "]")
        for node in nodes:
            a, b = node_span(node, lines)
            chunks += ["", "", "".join(lines[a:b]).rstrip("\n")]
        text = "\n".join(chunks) + "\n"
        sib = [_render_from(relative(q, part, False), [(n, None) for n in names], "")
               for q, names in siblings.items()]
        out[part] = (text, sib)
    if split.main:
        lines_ = [f'"""Deprecated: split into {", ".join(f"`{p}`" for p in public)}; this alias goes in the '
                  f'next release."""', "", SHIM_MARK, "import warnings as _warnings", ""]
        for part, names in public.items():
            if names:
                lines_.append(_render_from(relative(part, mod, False), [(n, None) for n in names], ""))
        lines_ += ["", f'_warnings.warn("{mod} is deprecated: import {split.main}", DeprecationWarning, stacklevel=2)',
                   "", "__all__ = [" + ", ".join(f'"{n}"' for n in (all_names or sum(public.values(), []))) + "]", ""]
        return out, "\n".join(lines_)
    face = [f'"""{_wrap(split.face_doc)}\n\n{doc}\n\n{may_import(mod)}\n"""', INIT_MARK, ""]
    for part, names in public.items():
        if names:
            face.append(_render_from("." + part.rsplit(".", 1)[1], [(n, None) for n in names], ""))
    face += ["", "__all__ = [" + ", ".join(f'"{n}"' for n in (all_names or sum(public.values(), []))) + "]", ""]
    return out, "\n".join(face)


def extract_definition(src_text: str, name: str) -> tuple[str, str, list[str]] | None:
    """(source without the definition, the definition's text, header imports it needs)."""
    tree = ast.parse(src_text)
    lines = src_text.splitlines(keepends=True)
    for node in tree.body:
        if name in top_level_names(node) and not is_header(node):
            a, b = node_span(node, lines)
            code = "".join(lines[a:b])
            rest = "".join(lines[:a]) + "".join(lines[b:])
            need = prune_header([n for n in tree.body if is_header(n)], used_names(node), src_text)
            return rest, code, [h for h in need if h and "__future__" not in h]
    return None


def insert_definition(dst_text: str, code: str, imports: list[str], name: str) -> str:
    tree = ast.parse(dst_text)
    if any(name in top_level_names(n) for n in tree.body if not is_header(n)):
        return dst_text
    lines = dst_text.splitlines(keepends=True)
    bound = {a.asname or a.name.split(".")[0] for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))
             for a in n.names}
    header_end = max([n.end_lineno for n in tree.body if is_header(n)] or [0])
    outside = [n.end_lineno for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))
               and not (isinstance(n, ast.ImportFrom) and (n.level or (n.module or "").startswith(PKG)))]
    insert_at = max(outside or [header_end])
    new_imports = []
    for imp in imports:
        node = ast.parse(imp).body[0]
        names = {a.asname or a.name.split(".")[0] for a in node.names}
        if not names <= bound:
            new_imports.append(imp)
    first_def = next((n for n in tree.body if not is_header(n) and n.lineno > header_end
                      and isinstance(n, (ast.FunctionDef, ast.ClassDef))), None)
    at = node_span(first_def, lines)[0] if first_def else len(lines)
    out = (lines[:insert_at] + [i + "\n" for i in new_imports] + lines[insert_at:at] + [code, "\n\n"]
           + lines[at:])
    text = "".join(out)
    # add to __all__
    tree = ast.parse(text)
    for node in tree.body:
        if top_level_names(node) == ["__all__"] and isinstance(node, ast.Assign):
            names = list(ast.literal_eval(node.value))
            if name not in names:
                offs = _line_offsets(text)
                s = offs[node.lineno - 1] + node.col_offset
                e = offs[node.end_lineno - 1] + node.end_col_offset
                seg = text[s:e]
                close = seg.rstrip()[-1]
                i = seg.rindex(close)
                seg = seg[:i].rstrip().rstrip(",") + f', "{name}"' + seg[i:]
                text = text[:s] + seg + text[e:]
            break
    return text


# ----------------------------------------------------------------------------------------
# Shims, inits, thin scripts, pyproject
# ----------------------------------------------------------------------------------------

def split_shim_text(root: Path, mod: str, split: Split) -> str:
    """The old path of a module split into sibling modules: their public names, with a warning."""
    public = OrderedDict()
    for part in split.parts:
        p = root / mod_to_path(part)
        if not p.exists():
            continue
        tree = ast.parse(p.read_text())
        names = next((list(ast.literal_eval(n.value)) for n in tree.body
                      if isinstance(n, ast.Assign) and top_level_names(n) == ["__all__"]), None)
        if names is None:
            names = [n for node in tree.body if not is_header(node) for n in top_level_names(node)
                     if not n.startswith("_")]
        public[part] = names
    lines = ['"""' + _wrap(f'Deprecated: split into {", ".join(f"`{p}`" for p in public)}; this alias goes in '
                           'the next release.') + '"""', "", SHIM_MARK, "import warnings as _warnings", ""]
    for part, names in public.items():
        if names:
            lines.append(_render_from(relative(part, mod, False), [(n, None) for n in names], ""))
    lines += ["", "_warnings.warn(", f'    "{mod} is deprecated: import {split.main}", DeprecationWarning, stacklevel=2', ")",
              "", "__all__ = [", *[f'    "{n}",' for names in public.values() for n in names], "]", ""]
    return "\n".join(lines)


def shim_text(old: str, new: str) -> str:
    parent_new, last = new.rsplit(".", 1)
    rel = relative(parent_new, old, False)
    return (f'"""Deprecated: moved to `{new}`; this alias goes in the next release."""\n\n'
            f"{SHIM_MARK}\n"
            "import sys as _sys\n"
            "import warnings as _warnings\n\n"
            f"from {rel} import {last} as _module\n\n"
            "_warnings.warn(\n"
            f'    "{old} is deprecated: import {new}", DeprecationWarning, stacklevel=2\n'
            ")\n"
            "_sys.modules[__name__] = _module\n")


def _wrap(text: str) -> str:
    return "\n".join(textwrap.fill(par, 92) if par.strip() and "\n" not in par.strip() else par
                     for par in text.split("\n\n")) if text else text


def may_import(wing: str) -> str:
    return _wrap(f"May import: {dict(WINGS).get(wing, ('', 'everything'))[1]} (data flows {FLOW}).")


def wing_init_text(wing: str, old_doc: str = "") -> str:
    job, _ = WINGS[wing]
    body = f"{_wrap(job)}\n\n{old_doc}\n\n" if old_doc else f"{_wrap(job)}\n\n"
    return f'"""{body}{may_import(wing)}\n"""\n\n{INIT_MARK}\n'


def thin_script(name: str, src: str, cli_mod: str) -> str:
    tree = ast.parse(src)
    doc = (ast.get_docstring(tree) or name).splitlines()[0]
    main_if = [n for n in tree.body if isinstance(n, ast.If) and "__name__" in ast.unparse(n.test)]
    block = "\n".join(ast.get_source_segment(src, n) for n in main_if) or 'if __name__ == "__main__":\n    sys.exit(main())'
    used = used_names(ast.parse(block)) - {"__name__", "__main__", "sys"}
    names = sorted(used & {n for node in tree.body for n in
                           (top_level_names(node) if not is_header(node) else
                            [a.asname or a.name.split(".")[0] for x in ast.walk(node)
                             if isinstance(x, (ast.Import, ast.ImportFrom)) for a in x.names])})
    names = sorted(set(names) | {"main"})
    return (f'"""{doc}\n\nThe command lives in `{cli_mod}`; this file runs it from a checkout."""\n\n'
            f"{SHIM_MARK}\n"
            "import sys\n\n"
            f"from {cli_mod} import {', '.join(names)}\n\n"
            f"{block}\n")


def update_pyproject(root: Path) -> None:
    path = root / "pyproject.toml"
    text = path.read_text()
    pkgs = sorted({".".join(p.parent.relative_to(root).parts) for p in (root / PKG).rglob("__init__.py")
                   if "__pycache__" not in p.parts})
    m = re.search(r"(?ms)^packages = \[\n(.*?)^\]", text)
    if not m:
        print("NOTE: pyproject.toml has no `packages = [` list; add the wings by hand:", pkgs)
        return
    have = re.findall(r'"([^"]+)"', m.group(1))
    keep = [p for p in have if not (root / Path(*p.split(".")) / "__init__.py").exists()]  # package-dir ones
    names = sorted(set(pkgs) | set(keep))
    new = "packages = [\n" + "".join(f'  "{p}",\n' for p in names) + "]"
    text = text[: m.start()] + new + text[m.end():]
    path.write_text(text)


# ----------------------------------------------------------------------------------------
# Apply
# ----------------------------------------------------------------------------------------

def git(root: Path, *args: str) -> None:
    subprocess.run(["git", *args], cwd=root, check=True)


def git_mv(root: Path, old: Path, new: Path, dry: bool) -> None:
    if dry:
        print(f"  git mv {old} {new}")
        return
    (root / new).parent.mkdir(parents=True, exist_ok=True)
    tracked = subprocess.run(["git", "ls-files", "--error-unmatch", str(old)], cwd=root,
                             capture_output=True).returncode == 0
    if tracked:
        git(root, "mv", str(old), str(new))
    else:
        (root / old).rename(root / new)


def python_files(root: Path) -> list[Path]:
    out = []
    for top in (PKG, "scripts", "tests", "benchmarks", "docs"):
        for p in sorted((root / top).rglob("*.py")) if (root / top).exists() else []:
            if "__pycache__" not in p.parts:
                out.append(p.relative_to(root))
    for p in sorted(root.glob("*.py")):
        out.append(p.relative_to(root))
    return out


def text_files(root: Path) -> list[Path]:
    out = []
    for p in root.rglob("*"):
        rel = p.relative_to(root)
        if any(part in TEXT_SKIP_DIRS or part.endswith(".egg-info") for part in rel.parts):
            continue
        if p.name in TEXT_SKIP_NAMES:
            continue
        if p.is_file() and (p.suffix in TEXT_SUFFIXES or p.name == "Makefile"):
            out.append(rel)
    return sorted(out)


def run(root: Path, dry: bool, shims: bool = True) -> int:
    plan = make_plan(root)
    print("== plan: module moves")
    for old, new in plan.modmap.items():
        state = "done" if not (root / mod_to_path(old)).exists() or is_shim(root / mod_to_path(old)) else "todo"
        if old.startswith(PKG + ".scripts."):
            state = "done" if (root / mod_to_path(new)).exists() else "todo"
        print(f"  {old:32s} -> {new:36s} [{state}]")
    for mod, assign in plan.index.items():
        parts = OrderedDict()
        for n, p in assign.items():
            parts.setdefault(p, []).append(n)
        for p, ns in parts.items():
            print(f"  {mod:32s} => {p:36s} {len(ns)} definitions")
    for note in plan.notes:
        print("NOTE:", note)
    for mod in plan.unplaced:
        print(f"UNPLACED: {mod} (stays where it is; its imports are rewritten). "
              f"Add a line to MOVES in tools_move/move.py to move it.")

    # 1. read every python file at its current path, compute the new path and text
    writes: dict[Path, str] = {}
    moves: list[tuple[Path, Path]] = []
    thin: dict[Path, str] = {}
    for rel in python_files(root):
        if is_shim(root / rel):
            continue
        ctx = path_to_mod(rel)
        src = (root / rel).read_text()
        if ctx and ctx[0] in SPLITS and not ctx[1]:
            parts, face = split_module(src, ctx[0], SPLITS[ctx[0]], plan.index[ctx[0]], plan)
            for part, (text, sib) in parts.items():
                new_ctx = (part, False)
                text = rewrite_text(rewrite_imports(text, plan, ctx, new_ctx), plan)
                text = text.replace("#<<SIBLINGS>>\n", "\n".join(sib) + ("\n" if sib else ""))
                writes[mod_to_path(part)] = text
            if SPLITS[ctx[0]].main:
                moves.append((rel, mod_to_path(SPLITS[ctx[0]].main)))
            else:
                writes[mod_to_path(ctx[0], True)] = rewrite_text(face, plan)
                moves.append((rel, None))
            continue
        new_ctx = ctx
        if ctx and ctx[0] in plan.modmap and not ctx[1]:
            new_ctx = (plan.modmap[ctx[0]], False)
        text = rewrite_text(rewrite_imports(src, plan, ctx, new_ctx), plan)
        new_rel = mod_to_path(*new_ctx) if new_ctx != ctx else rel
        if new_rel != rel:
            moves.append((rel, new_rel))
            if rel.parts[0] == "scripts":
                thin[rel] = thin_script(rel.stem, src, new_ctx[0])
        writes[new_rel] = text

    # 2. definitions moved between modules (after the module moves: paths are new ones)
    for (old_mod, name), home in NAME_MOVES.items():
        src_path = mod_to_path(plan.modmap.get(old_mod, old_mod))
        dst_path = mod_to_path(home)
        if src_path not in writes or dst_path not in writes:
            continue
        got = extract_definition(writes[src_path], name)
        if got is None:
            continue
        rest, code, imports = got
        writes[dst_path] = insert_definition(writes[dst_path], code, imports, name)
        rel_home = relative(home, plan.modmap.get(old_mod, old_mod), False)
        rest = _add_import_after_header(rest, f"from {rel_home} import {name}  # noqa: F401 (re-exported)")
        writes[src_path] = rest
        print(f"  moved {old_mod}.{name} -> {home} (re-exported from {plan.modmap.get(old_mod, old_mod)})")

    # 3. wings
    for wing in WINGS:
        if wing in SPLITS:
            continue
        p = mod_to_path(wing, True)
        if p in writes:
            text = writes[p]
            if INIT_MARK not in text:
                tree = ast.parse(text)
                old_doc = ast.get_docstring(tree) or ""
                body = text
                if old_doc:
                    first = tree.body[0]
                    lines = text.splitlines(keepends=True)
                    body = "".join(lines[first.end_lineno:])
                writes[p] = wing_init_text(wing, old_doc) + body
        elif not (root / p).exists():
            writes[p] = wing_init_text(wing)

    if dry:
        print("== dry run: moves")
        for a, b in moves:
            print(f"  {a} -> {b or '(split)'}")
        changed = [p for p, t in writes.items() if not (root / p).exists() or (root / p).read_text() != t]
        print(f"== dry run: {len(changed)} files would be written")
        return 0

    # 4. apply: moves (git mv keeps history), writes, shims, thin scripts
    for old, new in moves:
        if new is None:  # a split module: its file becomes a package
            pkg_init = mod_to_path(path_to_mod(old)[0], True)
            git_mv(root, old, pkg_init, dry)
        else:
            git_mv(root, old, new, dry)
    for p, text in writes.items():
        (root / p).parent.mkdir(parents=True, exist_ok=True)
        if not (root / p).exists() or (root / p).read_text() != text:
            (root / p).write_text(text)
    for old, new in MOVES.items():
        op = root / mod_to_path(old)
        if shims and not op.exists():
            op.write_text(shim_text(old, new))
    if shims:  # a command module without its thin script (a run with --no-shims before)
        for p in sorted((root / SCRIPTS_TO.replace(".", "/")).glob("*.py")):
            cmd = f"{SCRIPTS_TO}.{p.stem}"
            if p.stem == "__init__" or cmd in SPLITS.get(SCRIPTS_TO, Split({})).parts:
                continue
            script = root / "scripts" / p.name
            if not script.exists():
                script.write_text(thin_script(p.stem, p.read_text(), cmd))
    if shims:
        for rel, text in thin.items():
            (root / rel).write_text(text)
        for mod, sp in SPLITS.items():
            old = root / mod_to_path(mod)
            if sp.main and not old.exists():
                old.write_text(split_shim_text(root, mod, sp))
    # 5. text files
    for rel in text_files(root):
        p = root / rel
        text = p.read_text()
        new = rewrite_code_blocks(rewrite_text(text, plan), rel.suffix, plan)
        if new != text:
            p.write_text(new)
    for rel, old, new in SPECIAL_EDITS:
        p = root / rel
        if p.exists():
            text = p.read_text()
            if old in text:
                p.write_text(text.replace(old, new))
            elif new not in text:
                print(f"NOTE: special edit not applied ({rel}): {old!r} not found")
    update_pyproject(root)
    subprocess.run(["git", "add", "-A", PKG, "scripts", "tests", "benchmarks", "pyproject.toml"], cwd=root)
    print("== done; now: make install && python tools_move/checks.py")
    return 0


def _add_import_after_header(text: str, line: str) -> str:
    if line.split("  #")[0] in text:
        return text
    tree = ast.parse(text)
    end = max([n.end_lineno for n in tree.body if is_header(n)] or [0])
    lines = text.splitlines(keepends=True)
    return "".join(lines[:end] + [line + "\n"] + lines[end:])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=Path.cwd())
    ap.add_argument("--dry-run", action="store_true")
    ap.add_argument("--no-shims", action="store_true",
                    help="move without writing the old paths (commit that for a clean `git log --follow`), "
                         "then run again without it to add the shims and thin scripts")
    args = ap.parse_args(argv)
    root = args.root.resolve()
    if not (root / PKG / "__init__.py").exists():
        print(f"error: {root} is not a pd_mujoco checkout", file=sys.stderr)
        return 2
    return run(root, args.dry_run, shims=not args.no_shims)


if __name__ == "__main__":
    sys.exit(main())
