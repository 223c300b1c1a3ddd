"""The atlas Zarr store: create, resume, write chunks, verify, read labels and slices."""

from __future__ import annotations

import importlib.metadata
import json
import shutil
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .compute import _assemble, compute_chunk, compute_part, warm_kernel
from .slices import liftoff_shares, point_labels
from .spec import _FORMAT, AXES, CATEGORICAL_AXES, DEFAULTS, LABELS, SECTION_SAMPLES, START_BOX, TASK_POINTS, AtlasSpec

if TYPE_CHECKING:
    import xarray as xr

    from ..folders import FolderClaim

__all__ = [
    "SETTLE_VARIABLES",
    "claim_store",
    "check_store",
    "check_intact",
    "run_atlas",
    "open_atlas",
    "atlas_info",
]


_VAR_ATTRS = {
    "class": {"long_name": "class of the paper start's orbit"},
    "period": {"long_name": "period k of a period-k orbit (0: not periodic)"},
    "progression": {"long_name": "mean progression per excitation period", "units": "l"},
    "lyapunov": {"long_name": "largest Lyapunov exponent", "units": "1/tau"},
    "theta_section": {"long_name": "theta at the last stroboscopic sections", "units": "rad"},
    "min_normal_force": {
        "long_name": "smallest normal force over the last block (the settled orbit), N / (m g)",
        "units": "1",
    },
    "attractors": {"long_name": "distinct attractors reached by the starts"},
    "basin_fraction": {"long_name": "share of the starts on the paper start's attractor"},
    "done": {"long_name": "chunk written"},
}


#: The variables of the settle-then-decide rules: {name: (dtype, attributes)}.
SETTLE_VARIABLES = {
    "periods_used": (np.int32, {"long_name": "excitation periods run before the decision, transient included"}),
    "lyapunov_lo": (float, {"long_name": "lower end of the exponent's interval (block estimates)", "units": "1/tau"}),
    "lyapunov_hi": (float, {"long_name": "upper end of the exponent's interval (block estimates)", "units": "1/tau"}),
    "first_liftoff": (
        float,
        {
            "long_name": "excitation periods from the start to the first lift-off (N < 0); NaN: never",
            "units": "periods",
        },
    ),
}


_AXIS_ATTRS = {
    "h": ("excitation amplitude h", "rad"),
    "omega": ("excitation frequency omega = Omega / omega_n", "1"),
    "rho": ("joint stiffness rho = k / (m g l)", "1"),
    "nu": ("joint damping nu = c / (m l^2 omega_n)", "1"),
    "lambda_": ("mass ratio lambda = M / m", "1"),
    "mu": ("Coulomb friction coefficient mu", "1"),
    "excitation": ("excitation reading", ""),
    "normal_force": ("normal-force variant", ""),
}


def _versions() -> dict:
    out = {}
    for pkg in ("pd_mujoco", "numpy", "numba", "mujoco", "dask", "distributed", "xarray", "zarr"):
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _template(spec: AtlasSpec):
    """The store's Dataset, lazily (dask) filled, chunked like the atlas."""
    import dask.array as da
    import xarray as xr

    dims, shape, chunks = spec.dims, spec.shape, spec.chunk_shape
    kinds = {"class": np.int8, "period": np.int16, "progression": float, "lyapunov": float, "min_normal_force": float}
    if spec.starts > 1:
        kinds.update(attractors=np.int16, basin_fraction=float)
    data: dict[str, Any] = {}
    for name, dt in kinds.items():
        fill = np.nan if dt is float else 0
        data[name] = (dims, da.full(shape, fill, dtype=dt, chunks=chunks), _VAR_ATTRS[name])
    for name, (dt, var_attrs) in SETTLE_VARIABLES.items():
        data[name] = (dims, da.full(shape, np.nan if dt is float else 0, dtype=dt, chunks=chunks), var_attrs)
    data["theta_section"] = (
        dims + ("section",),
        da.full(shape + (SECTION_SAMPLES,), np.nan, chunks=chunks + (SECTION_SAMPLES,)),
        _VAR_ATTRS["theta_section"],
    )
    data["done"] = (dims, da.zeros(shape, dtype=bool, chunks=chunks), _VAR_ATTRS["done"])
    data["class"][2].update(
        labels=list(LABELS),
        flag_values=list(range(len(LABELS))),
        flag_meanings=" ".join(s.replace(" ", "_") for s in LABELS),
    )
    coords = {}
    for n, v in spec.axes:
        long_name, units = _AXIS_ATTRS[n]
        arr = np.array(v, dtype=str if n in CATEGORICAL_AXES else float)
        coords[n] = (n, arr, {"long_name": long_name, "units": units})
    coords["section"] = (
        "section",
        np.arange(1 - SECTION_SAMPLES, 1),
        {"long_name": "section index relative to the last one"},
    )
    fixed = {n: spec.fixed.get(n, DEFAULTS[n]) for n in AXES if n not in dims}
    settings = {k: v for k, v in spec.to_dict().items() if k not in ("axes", "fixed")}
    attrs = {
        "format": _FORMAT,
        "title": "pd_mujoco parameter atlas",
        "fixed": fixed,
        "settings": settings,
        "start_box": {k: list(v) for k, v in START_BOX.items()},
        "versions": _versions(),
        "atlas_spec": json.dumps(spec.to_dict(), sort_keys=True, allow_nan=False),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def open_atlas(store: str | Path) -> xr.Dataset:
    """The atlas at `store` as an `xarray.Dataset` (lazy)."""
    import xarray as xr

    path = Path(store)
    if not path.exists():
        raise ValueError(f"no atlas at {path}")
    try:
        ds = xr.open_zarr(path, consolidated=None)
    except Exception as e:  # a folder that is not a Zarr store, or a broken one
        raise ValueError(f"{path} is not an atlas store ({type(e).__name__})") from None
    if ds.attrs.get("format") != _FORMAT:
        raise ValueError(f"{path} is not an atlas store (format {ds.attrs.get('format')!r})")
    return ds


def _stored_spec(store) -> AtlasSpec:
    return AtlasSpec.from_dict(json.loads(open_atlas(store).attrs["atlas_spec"]))


def _check_resume(store, spec: AtlasSpec) -> None:
    old = json.loads(open_atlas(store).attrs["atlas_spec"])
    new = spec.to_dict()
    new = json.loads(json.dumps(new, sort_keys=True))
    for key in sorted(set(old) | set(new)):
        if old.get(key) != new.get(key):

            def short(v):
                s = json.dumps(v)
                return s if len(s) <= 60 else s[:57] + "..."

            raise ValueError(
                f"--resume: {store} was made with other {key} ({short(old.get(key))} there, "
                f"{short(new.get(key))} now); pass --force to start it over"
            )


def _create(folder: Path, spec: AtlasSpec) -> Path:
    """Write the empty store (metadata, coordinates and the result-folder marker) as
    `folder`/store.zarr; returns its path."""
    from ..folders import write_marker

    # Zarr format 2: its string and consolidated-metadata encodings are settled (v3's are not yet).
    _template(spec).to_zarr(folder / "store.zarr", mode="w-", compute=False, consolidated=True, zarr_format=2)
    write_marker(folder / "store.zarr")
    return folder / "store.zarr"


#: The data variables with one Zarr chunk per atlas chunk (besides `done`).
_CHUNKED = (
    "class",
    "period",
    "progression",
    "lyapunov",
    "theta_section",
    "min_normal_force",
    "attractors",
    "basin_fraction",
)


def _verified_chunks(store, spec: AtlasSpec) -> tuple[set, set]:
    """(chunks done and intact, chunks marked done but damaged). A chunk is intact when its
    `done` flags are set and every variable's chunk file of it is there and decodes (a
    deleted chunk file reads as fill values, silently; a truncated one fails to decode)."""
    import zarr

    store = Path(store)
    arrays = []
    for name in _CHUNKED:
        meta = store / name / ".zarray"
        if meta.is_file():
            sep = json.loads(meta.read_text()).get("dimension_separator", ".")
            arrays.append((name, zarr.open_array(str(store / name), mode="r", zarr_format=2), sep))
    done = zarr.open_array(str(store / "done"), mode="r", zarr_format=2)
    intact, damaged = set(), set()
    for i in range(spec.n_chunks):
        region = tuple(spec.chunk_region(i).values())
        pos = [str(int(p)) for p in np.unravel_index(i, spec.chunk_grid)]
        try:
            if not np.all(done[region]):
                continue
            for name, arr, sep in arrays:
                if not (store / name / sep.join(pos + ["0"] * (arr.ndim - len(pos)))).is_file():
                    raise FileNotFoundError(name)
                arr[region]
        except Exception:  # a missing file, or numcodecs / blosc failing on a truncated one
            damaged.add(i)
            continue
        intact.add(i)
    return intact, damaged


def check_intact(store: str | Path) -> set:
    """The chunks done; refuses (ValueError, one line) a store with chunks marked done that
    are missing or unreadable, which `info` and `plot` would misreport or fail on."""
    intact, damaged = _verified_chunks(store, _stored_spec(store))
    if damaged:
        raise ValueError(
            f"{store}: {len(damaged)} chunk(s) marked done are missing or unreadable (a damaged "
            "store); run the same `atlas.py run` with --resume to recompute them"
        )
    return intact


def _write_chunk(store, spec: AtlasSpec, index: int, result: dict) -> None:
    """Write chunk `index`'s values, then (a second write) mark it done."""
    import xarray as xr

    region = spec.chunk_region(index)
    dims = spec.dims
    data = {n: ((dims + ("section",)) if v.ndim > len(dims) else dims, v) for n, v in result.items()}
    # every chunk file written, also one all fill value (NaN lyapunov): a missing file is damage
    xr.Dataset(data).to_zarr(store, region=region, mode="r+", consolidated=False, write_empty_chunks=True)
    block = tuple(s.stop - s.start for s in region.values())
    xr.Dataset({"done": (dims, np.ones(block, dtype=bool))}).to_zarr(
        store, region=region, mode="r+", consolidated=False, write_empty_chunks=True
    )


def claim_store(spec: AtlasSpec, store: str | Path, *, resume: bool = False, force: bool = False) -> FolderClaim:
    """Take `store` for a run of `spec` before any work starts (`folders.claim_folder`: a lock
    beside it, held until the claim is released; another run on it is refused).

    Refuses (ValueError, one line) an existing store without resume or force, a folder
    that is not a store of this package with force (`folders.is_result_folder`), resume
    without a store or on a store made with another spec. Returns the `folders.FolderClaim`.
    """
    from ..folders import claim_folder

    if resume and force:
        raise ValueError("--resume and --force exclude each other")
    if resume and not Path(store).exists():
        raise ValueError(f"--resume: no atlas at {store}")
    claim = claim_folder(store, force=force, resume=resume)
    try:
        if resume:
            _check_resume(store, spec)
    except BaseException:
        claim.release()
        raise
    return claim


def check_store(spec: AtlasSpec, store: str | Path, *, resume: bool = False, force: bool = False) -> None:
    """Refuse what `run_atlas` would refuse about `store` (see `claim_store`), taking nothing."""
    claim_store(spec, store, resume=resume, force=force).release()


def run_atlas(
    spec: AtlasSpec,
    store: str | Path | FolderClaim,
    *,
    client: Any = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int], None] | None = None,
    start: Callable[[int, int], None] | None = None,
    warn: Callable[[str], None] | None = None,
    task_points: int = TASK_POINTS,
) -> Path:
    """Compute the atlas `spec` into the Zarr store `store` (a folder).

    Args:
        store: the store's path, or a `folders.FolderClaim` of it from `claim_store` (released
            when the run ends).
        client: a `distributed.Client` (see `executor.dask_client`); None computes the
            chunks one after the other in this process.
        resume: continue the store `store`, which must hold the same spec: only the chunks
            not done are computed; so are chunks marked done whose files are missing or
            unreadable (a damaged store), with a message to `warn`.
        force: replace an existing `store`: the new store is computed beside it and takes
            its place only once complete; until then (and if the run is interrupted or
            fails) the old store stays as it was.
        progress: called with the number of points each written chunk adds.
        start: called once with (points already done, total points) before work starts.
        warn: called with one line about damaged chunks being recomputed.
        task_points: on a client, at most this many points per task (`TASK_POINTS`); a
            chunk is written once all its tasks are in. The store does not depend on it.

    Raises:
        ValueError (one line): see `claim_store`.
    """
    from ..folders import MARKER, FolderClaim, _no_interrupt, put_in_place, write_marker

    claim = store if isinstance(store, FolderClaim) else claim_store(spec, store, resume=resume, force=force)
    written = True
    try:
        if resume:
            done, damaged = _verified_chunks(claim.path, spec)
            if damaged and warn is not None:
                warn(f"{len(damaged)} chunk(s) marked done are missing or unreadable; computing them again")
            if not (claim.path / MARKER).is_file():  # a store made before the marker existed
                write_marker(claim.path)
            _compute(spec, claim.path, done, client, progress, start, task_points)
            return claim.path
        tmp = claim.staging()
        try:
            if claim.replace:
                # --force: the new store is computed beside the old one, which stays whole
                # until the new one is complete (an interruption or a crash keeps the old)
                written = False
                _compute(spec, _create(tmp, spec), set(), client, progress, start, task_points)
                with _no_interrupt():
                    put_in_place(tmp / "store.zarr", claim)
                written = True
            else:
                # a new store goes in place at once, so that an interrupted run can --resume
                with _no_interrupt():
                    put_in_place(_create(tmp, spec), claim)
                _compute(spec, claim.path, set(), client, progress, start, task_points)
        finally:
            with _no_interrupt():
                shutil.rmtree(tmp, ignore_errors=True)
    finally:
        claim.release(written=written)
    return claim.path


def _compute(spec: AtlasSpec, store: Path, done: set, client, progress, start, task_points: int) -> None:
    """Compute and write the chunks not in `done`."""
    todo = [i for i in range(spec.n_chunks) if i not in done]
    if start is not None:
        done_points = spec.size - sum(_chunk_size(spec, i) for i in todo)
        start(done_points, spec.size)
    if client is None:
        warm_kernel()
        for i in todo:
            _write_chunk(store, spec, i, compute_chunk(spec, i))
            if progress:
                progress(_chunk_size(spec, i))
        return
    from distributed import as_completed

    from ..executor import warm_up

    warm_up(client, warm_kernel, "pd_mujoco-numba-kernel")
    run_id = uuid.uuid4().hex[:8]  # fresh task keys: a resumed run never meets an old run's results
    parts = {i: -(-_chunk_size(spec, i) // int(task_points)) for i in todo}
    # submitted chunk by chunk: the scheduler hands them out in this order, so few chunks
    # are part-done at any time (an interruption loses little)
    futures = {
        client.submit(compute_part, spec, i, j, parts[i], pure=False, key=f"atlas-{run_id}-chunk-{i}-{j}"): (i, j)
        for i in todo
        for j in range(parts[i])
    }
    got: dict[int, dict[int, Any]] = {i: {} for i in todo}
    try:
        for fut in as_completed(futures):
            i, j = futures[fut]
            got[i][j] = fut.result()
            fut.release()
            if len(got[i]) == parts[i]:
                results = got.pop(i)
                _write_chunk(store, spec, i, _assemble(spec, i, [results[j] for j in range(parts[i])]))
                if progress:
                    progress(_chunk_size(spec, i))
    finally:
        client.cancel(list(futures))


def _chunk_size(spec: AtlasSpec, index: int) -> int:
    return int(np.prod([s.stop - s.start for s in spec.chunk_region(index).values()]))


def atlas_info(store: str | Path) -> dict:
    """{'kind': 'atlas', 'axes': {name: values}, 'fixed', 'settings', 'points', 'done_points', 'chunks',
    'done_chunks', 'classes': {label: count over the done points}, 'liftoff': `liftoff_shares`,
    'periods_used': {'mean', 'max'} over the done points (None if none)}: plain JSON, no NaN."""
    done_chunks = check_intact(store)
    ds = open_atlas(store)
    spec = _stored_spec(store)
    done = ds["done"].values
    labels = point_labels(ds)[done]
    names, counts = np.unique(labels, return_counts=True)
    used = np.asarray(ds["periods_used"].values)[done]
    return {
        "kind": "atlas",
        "axes": {n: list(v) for n, v in spec.axes},
        "fixed": ds.attrs["fixed"],
        "settings": ds.attrs["settings"],
        "versions": ds.attrs["versions"],
        "points": spec.size,
        "done_points": int(done.sum()),
        "chunks": spec.n_chunks,
        "done_chunks": len(done_chunks),
        "classes": {str(n): int(c) for n, c in zip(names, counts)},
        "liftoff": liftoff_shares(ds),
        "periods_used": {
            "mean": float(used.mean()) if used.size else None,
            "max": int(used.max()) if used.size else None,
        },
    }
