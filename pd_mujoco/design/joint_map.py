"""The joint map: each design's best robust speed over a logarithmic grid of joint stiffness
k [N m/rad] and damping c [N m s/rad] at one torque bound, every cell its own optimised
gait, warm-started from its neighbours, stored in a resumable Zarr store.

**Cells.** `JointMapSpec` spans k and c each over `cells` logarithmic values from
paper / `span` to paper x `span` (the paper's joint, k = 0.26487 N m/rad and
c = 0.015440 N m s/rad, is the centre cell when `cells` is odd). A cell is the gait study's
robust problem (`ProblemSpec(params, robust=True)`: settled speed, the worst over the
nominal floor and body and `ROBUSTNESS_SET`, every rule on every member) at that joint.
It runs two independent BIPOP-CMA-ES searches (`optimize.run_searches`), each from its own
start with its own seed, and stores the faster's speed and gait; the cell is
**converged** when both found a feasible gait and agree within `CELL_TOLERANCE` (1 %).

**Warm starts.** The centre cell starts from the shipped library's robust and settled
optima at the bound (`library.library_starts`, fitted into the rules); every other cell
from the optima of its neighbours one step nearer the centre along k and along c
(`JointMapSpec.dependencies`; a cell on the centre's row or column has one, and takes the
library's robust optimum as its second start), each fitted into the cell's rules and sped
up until they bind (`codesign.fit_start`). A neighbour without a feasible gait is
replaced by the next library start. So a cell's result depends only on its dependencies'
stored gaits: the cells run in any order the dependencies allow, on any number of
workers, and an interrupted map resumed computes the same store as an uninterrupted one.

**Seeds.** Cell (design, i, j)'s two searches take the first two children of
`SeedSequence(seed, spawn_key=(DESIGNS.index(design), i, j))`, in pycma's 1 .. 2^31 - 1.

**Store.** `create_store` / `write_cell` / `done_cells` / `open_map`: variables over the
named dimensions (design, k, c) (the gait also over `parameter`), one Zarr chunk per cell,
each cell's values written before its `done` flag, so that a run killed mid-cell leaves
that cell to be computed again; `done_cells` checks every cell marked done decodes."""

from __future__ import annotations

import importlib.metadata
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .. import checks
from ..params import Params
from ..targets.gait import DESIGNS, EQ8_FIELDS
from .codesign import fit_start
from .library import library_starts
from .optimize import run_searches
from .problem import GaitProblem, ProblemSpec
from .search_jobs import SEED_MODULUS, SearchJob

__all__ = [
    "JointMapSpec",
    "MAP_DESIGNS",
    "MAP_FORMAT",
    "CELL_TOLERANCE",
    "CELL_SIGMA",
    "CELL_RESTARTS",
    "map_cell",
    "create_store",
    "write_cell",
    "done_cells",
    "open_map",
    "compute_map",
]


#: The designs a joint map covers (the pdc is the parallel design's k = c = 0 corner).
MAP_DESIGNS = ("viscoelastic", "series")


#: The store's format tag.
MAP_FORMAT = "pd_mujoco-joint-map-1"


#: A cell's two searches agreeing within this share of the faster: converged.
CELL_TOLERANCE = 0.01


#: The cell searches' initial step (unit-box units) and BIPOP restart limit: local
#: searches from a neighbour's optimum (a step of 0.1 left the warm starts unimproved on
#: a 3 x 3 trial; 0.03 improved the series cells by up to 3 %).
CELL_SIGMA = 0.03
CELL_RESTARTS = 2


@dataclass(frozen=True)
class JointMapSpec:
    """One joint map (module docstring).

    Attributes:
        designs: of `MAP_DESIGNS`.
        torque_limit_Nm: the bound [N m] (the motor's stall torque).
        cells: values per axis, k and c alike (2..64).
        span: k and c run from paper / span to paper x span (> 1, <= 1000).
        budget: evaluations per search (two per cell).
        seed: the root of every cell's seeds.
        params: the robot; its k and c are the grid's centre (the paper's joint).
    """

    designs: tuple = MAP_DESIGNS
    torque_limit_Nm: float = 0.45
    cells: int = 25
    span: float = 20.0
    budget: int = 300
    seed: int = 0
    params: Params = field(default_factory=Params.paper)

    def __post_init__(self):
        object.__setattr__(self, "designs", tuple(self.designs))
        if not self.designs:
            raise ValueError("designs must name at least one of viscoelastic, series")
        for d in self.designs:
            checks.one_of(MAP_DESIGNS, design=d)
        object.__setattr__(self, "torque_limit_Nm", checks.positive(torque_limit_Nm=self.torque_limit_Nm))
        checks.integer(cells=self.cells, minimum=2, maximum=64)
        span = checks.positive(span=self.span)
        if not 1.0 < span <= 1000.0:
            raise ValueError(f"span must be above 1 and at most 1000, got {self.span!r}")
        checks.integer(budget=self.budget, minimum=10)
        checks.integer(seed=self.seed, minimum=0)
        checks.instance(Params, params=self.params)
        checks.positive(
            **{"params.k (the grid's centre)": self.params.k, "params.c (the grid's centre)": self.params.c}
        )

    @property
    def k_values(self) -> np.ndarray:
        """(cells,) stiffnesses [N m/rad], logarithmic."""
        return np.geomspace(self.params.k / self.span, self.params.k * self.span, self.cells)

    @property
    def c_values(self) -> np.ndarray:
        """(cells,) dampings [N m s/rad], logarithmic."""
        return np.geomspace(self.params.c / self.span, self.params.c * self.span, self.cells)

    @property
    def centre(self) -> int:
        """The index of the value nearest the centre joint on each axis."""
        return self.cells // 2

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.designs), self.cells, self.cells)

    def cell_params(self, i: int, j: int) -> Params:
        """The robot with cell (i, j)'s joint: k = k_values[i], c = c_values[j]."""
        return self.params.replace(k=float(self.k_values[i]), c=float(self.c_values[j]))

    def problem(self, design: str, i: int, j: int) -> GaitProblem:
        """Cell (design, i, j)'s robust problem (module docstring)."""
        return ProblemSpec(self.cell_params(i, j), robust=True).build(design, self.torque_limit_Nm)

    def dependencies(self, i: int, j: int) -> list[tuple[int, int]]:
        """The neighbours one step nearer the centre along k and along c ([] at the centre)."""
        c0 = self.centre
        out = []
        if i != c0:
            out.append((i - int(np.sign(i - c0)), j))
        if j != c0:
            out.append((i, j - int(np.sign(j - c0))))
        return out

    def seeds(self, design: str, i: int, j: int) -> tuple[int, int]:
        """Cell (design, i, j)'s two pycma seeds (module docstring)."""
        root = np.random.SeedSequence(self.seed, spawn_key=(DESIGNS.index(design), i, j))
        a, b = (int(child.generate_state(1)[0]) % SEED_MODULUS + 1 for child in root.spawn(2))
        return a, b

    def to_dict(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        return {**out, "designs": list(self.designs), "params": self.params.as_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> JointMapSpec:
        return cls(**{**d, "designs": tuple(d["designs"]), "params": Params(**d["params"])})


def _library_order(label: str) -> int:
    """Library starts robust first, then settled, then from-rest; own bound before neighbours."""
    rank = 0 if "robust" in label else 1 if "settled" in label else 2
    return 2 * rank + ("time x" in label)


def map_cell(spec: JointMapSpec, design: str, i: int, j: int, neighbours: Sequence[np.ndarray]) -> dict:
    """Cell (design, i, j) (module docstring): two searches, from the neighbours' gait
    vectors (`neighbours`, NaN rows for a neighbour without a feasible gait) and, to make
    two, the library's starts. Returns {'speed' [m/s] (NaN: none feasible), 'speeds' (2,)
    (each search's), 'converged', 'gait' (d,) (`Gait.vector` order, NaN if none),
    'cost_of_transport', 'period_s', 'distance_m' (per settled cycle, nominal floor),
    'evaluations'}."""
    problem = spec.problem(design, i, j)
    starts = [(f"neighbour {n}", fit_start(problem, x)) for n, x in enumerate(neighbours) if np.all(np.isfinite(x))]
    if len(starts) < 2:
        lib = sorted(library_starts(problem), key=lambda s: _library_order(s[0]))
        starts += lib[: 2 - len(starts)]
    if len(starts) < 2:  # no library at this bound: the design's default gait
        starts.append(("default", problem.start()))
    seeds = spec.seeds(design, i, j)
    jobs = [
        SearchJob(problem, label, tuple(z), spec.budget, s, CELL_SIGMA, CELL_RESTARTS)
        for (label, z), s in zip(starts[:2], seeds)
    ]
    searches = run_searches(jobs)
    speeds = np.array([s.speed if s.best is not None else math.nan for s in searches])
    best = max(searches, key=lambda s: s.speed)
    out = {
        "speed": math.nan,
        "speeds": speeds,
        "converged": False,
        "gait": np.full(len(EQ8_FIELDS), math.nan),
        "cost_of_transport": math.nan,
        "period_s": math.nan,
        "distance_m": math.nan,
        "evaluations": int(sum(s.evaluations for s in searches)),
    }
    if best.best is None or best.z is None:
        return out
    r = best.best.result
    assert r is not None  # a feasible assessment has a result
    gait = problem.gait(best.z)
    lo = float(np.nanmin(speeds))
    out.update(
        speed=float(best.speed),
        converged=bool(np.all(np.isfinite(speeds)) and best.speed - lo <= CELL_TOLERANCE * best.speed),
        gait=gait.vector(),
        cost_of_transport=float(r.cost_of_transport),
        period_s=float(gait.period),
        distance_m=float(r.distance_per_cycle_m),
    )
    return out


#: The stored variables: {name: (dtype, fill, long name, units)}, over (design, k, c).
_VARIABLES = {
    "speed": (float, math.nan, "best robust settled speed (worst of the robustness set)", "m/s"),
    "speed_a": (float, math.nan, "robust speed of the first search", "m/s"),
    "speed_b": (float, math.nan, "robust speed of the second search", "m/s"),
    "converged": (bool, False, "the two searches agree within 1 %", ""),
    "cost_of_transport": (float, math.nan, "cost of transport of the best gait, nominal floor", "1"),
    "period_s": (float, math.nan, "period of the best gait", "s"),
    "distance_m": (float, math.nan, "distance per settled cycle of the best gait, nominal floor", "m"),
    "evaluations": (np.int32, 0, "evaluations of the cell's searches", ""),
    "gait": (float, math.nan, "the best gait's parameters (Gait.vector order)", ""),
    "done": (bool, False, "cell written", ""),
}


def _versions() -> dict:
    def version(pkg):
        try:
            return importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            return "not installed"

    return {pkg: version(pkg) for pkg in ("pd_mujoco", "numpy", "numba", "cma", "zarr", "xarray")}


def create_store(path: Path, spec: JointMapSpec) -> Path:
    """Write the empty store at `path` (metadata, coordinates; Zarr format 2, consolidated)."""
    import dask.array as da
    import xarray as xr

    dims, shape = ("design", "k", "c"), spec.shape
    data: dict[str, Any] = {}
    for name, (dt, fill, long_name, units) in _VARIABLES.items():
        extra = (len(EQ8_FIELDS),) if name == "gait" else ()  # the gait: over its parameters too
        arr = da.full(shape + extra, fill, dtype=dt, chunks=(1, 1, 1) + extra)
        data[name] = (dims + ("parameter",) * len(extra), arr, {"long_name": long_name, "units": units})
    nd = spec.params.nondimensional()
    coords = {
        "design": ("design", np.array(spec.designs, dtype=str)),
        "k": ("k", spec.k_values, {"long_name": "joint stiffness k", "units": "N m/rad"}),
        "c": ("c", spec.c_values, {"long_name": "joint damping c", "units": "N m s/rad"}),
        "rho": ("k", spec.k_values / nd.torque_Nm, {"long_name": "rho = k / (m g l)"}),
        "nu": ("c", spec.c_values / (spec.params.m * spec.params.l**2 * nd.omega_n), {"long_name": "nu"}),
        "parameter": ("parameter", np.array(EQ8_FIELDS, dtype=str)),
    }
    spec_text = json.dumps(spec.to_dict(), sort_keys=True, allow_nan=False)
    attrs = {"format": MAP_FORMAT, "title": "pd_mujoco joint map", "map_spec": spec_text, "versions": _versions()}
    xr.Dataset(data, coords=coords, attrs=attrs).to_zarr(
        path, mode="w-", compute=False, consolidated=True, zarr_format=2
    )
    return path


def open_map(path: str | Path):
    """The map at `path` as an `xarray.Dataset` (loaded); ValueError (one line) if it is not one."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise ValueError(f"no joint map at {path}")
    try:
        ds = xr.open_zarr(path, consolidated=None)
    except Exception as e:  # not a Zarr store, or a broken one
        raise ValueError(f"{path} is not a joint map store ({type(e).__name__})") from None
    if ds.attrs.get("format") != MAP_FORMAT:
        raise ValueError(f"{path} is not a joint map store (format {ds.attrs.get('format')!r})")
    return ds.load()


def stored_spec(path: str | Path) -> JointMapSpec:
    """The `JointMapSpec` a store was made with."""
    import zarr

    return JointMapSpec.from_dict(json.loads(str(zarr.open_group(str(path), mode="r").attrs["map_spec"])))


def write_cell(path: Path, spec: JointMapSpec, design: str, i: int, j: int, cell: dict) -> None:
    """Write one cell's values (`map_cell`), then its `done` flag."""
    import zarr

    from ..folders import _no_interrupt

    g: Any = zarr.open_group(str(path), mode="r+", zarr_format=2)
    d = spec.designs.index(design)
    values = {
        **{n: cell[n] for n in _VARIABLES if n in cell},
        "speed_a": cell["speeds"][0],
        "speed_b": cell["speeds"][1],
    }
    with _no_interrupt():
        for name, v in values.items():
            if name == "gait":
                g[name][d, i, j, :] = v
            else:
                g[name][d, i, j] = v
        g["done"][d, i, j] = True


def done_cells(path: Path, spec: JointMapSpec) -> dict[tuple[str, int, int], np.ndarray]:
    """{(design, i, j): gait vector} of the cells marked done whose every value decodes
    (a cell whose chunk is missing or truncated is left to compute again)."""
    import zarr

    g: Any = zarr.open_group(str(path), mode="r", zarr_format=2)
    done = np.asarray(g["done"][...])
    arrays = [g[n] for n in _VARIABLES if n not in ("done", "gait")]
    out = {}
    for d, i, j in zip(*np.nonzero(done)):
        try:
            for arr in arrays:
                arr[d, i, j]
            out[(spec.designs[d], int(i), int(j))] = np.asarray(g["gait"][d, i, j, :])
        except Exception:  # a truncated chunk (numcodecs failing on it): computed again
            continue
    return out


def _warm() -> None:
    from .optimize import warm_evaluator

    warm_evaluator()


def compute_map(
    spec: JointMapSpec,
    path: Path,
    *,
    client: Any = None,
    progress: Callable[[int, int], object] | None = None,
    seconds: float | None = None,
) -> int:
    """Compute every cell of `spec` not yet done into the store at `path` (module docstring):
    a cell is submitted once its dependencies are written; on `client` (Dask), else in this
    process. progress(done, total) after each cell. seconds: no cell is started after this
    long [s] (those running finish); the rest stay for a resumed run. Returns the cells done."""
    import time

    stop = math.inf if seconds is None else time.monotonic() + checks.positive(seconds=seconds)
    done = done_cells(path, spec)
    total = len(spec.designs) * spec.cells**2
    todo = {(d, i, j) for d in spec.designs for i in range(spec.cells) for j in range(spec.cells)} - set(done)
    nan = np.full(len(EQ8_FIELDS), math.nan)

    def ready(key) -> bool:
        d, i, j = key
        return all((d, a, b) in done for a, b in spec.dependencies(i, j))

    def neighbours(key) -> list[np.ndarray]:
        d, i, j = key
        return [done.get((d, a, b), nan) for a, b in spec.dependencies(i, j)]

    def record(key, cell) -> None:
        d, i, j = key
        write_cell(path, spec, d, i, j, cell)
        done[key] = cell["gait"]
        if progress:
            progress(len(done), total)

    order = sorted(todo, key=lambda k: (abs(k[1] - spec.centre) + abs(k[2] - spec.centre), k))
    if client is None:
        for key in order:  # by distance from the centre: every dependency comes first
            if time.monotonic() > stop:
                break
            record(key, map_cell(spec, *key, neighbours(key)))
        return len(done)
    from distributed import as_completed

    from ..executor import warm_up

    warm_up(client, _warm, "pd_mujoco-gait-evaluator")
    pending = set(order)
    running: dict = {}
    queue = as_completed()

    def submit_ready() -> None:
        if time.monotonic() > stop:
            return
        for key in sorted((k for k in pending if ready(k)), key=order.index):
            pending.discard(key)
            fut = client.submit(map_cell, spec, *key, neighbours(key), pure=False)
            running[fut.key] = (key, fut)
            queue.add(fut)

    submit_ready()
    try:
        for fut in queue:
            key, _ = running.pop(fut.key)
            record(key, fut.result())
            fut.release()
            submit_ready()
    finally:
        client.cancel([f for _, f in running.values()])
    return len(done)
