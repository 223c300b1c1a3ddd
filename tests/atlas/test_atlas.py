"""pd_mujoco.atlas: grids, chunks, the Zarr store, and execution on Dask.

The atlas computed on a 2-worker LocalCluster, on a real cluster started with Dask's own
commands (`dask scheduler`, `dask worker`, loopback only), after a worker is killed and after
the client is interrupted (Ctrl-C, then killed) and resumed, must equal the same grid
computed serially in this process, value for value. The per-point values must be those of
`analysis.settle` (the rules the atlas applies) on the kernel for the same parameters.
"""

import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pd_mujoco.analysis import make_case
from pd_mujoco.analysis.settle import SettleRules, settle
from pd_mujoco.atlas.compute import _attractors
from pd_mujoco.atlas.plots import plot_slice, slice_title
from pd_mujoco.atlas.slices import liftoff_shares, point_labels, select_slice
from pd_mujoco.atlas.spec import LABELS, AtlasSpec, parse_axis
from pd_mujoco.atlas.store import atlas_info, open_atlas, run_atlas
from pd_mujoco.engines.sweeps import block_advance
from pd_mujoco.executor import dask_client

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "atlas.py"
DASK = Path(sys.executable).with_name("dask")

#: Small and quick: lift-off (h = 1.5), chaos-free and chaotic corners, both excitations.
SMALL = AtlasSpec(
    axes=[parse_axis("h=0.6:1.5:3"), parse_axis("nu=0,0.6"), parse_axis("excitation=motor_angle,torque")],
    n_transient=20,
    n_periods=20,
    max_periods=80,
    lyapunov=True,
    starts=2,
    chunk_points=2,
)
#: Slow enough (about 2 s on one core) to be interrupted part way.
SLOW_AXES = ["h=0.4:1.2:8", "omega=1.2,1.7,2.2"]
SLOW = AtlasSpec(
    axes=[parse_axis(a) for a in SLOW_AXES],
    n_transient=250,
    n_periods=250,
    max_periods=250,
    lyapunov=True,
    chunk_points=2,
)
SLOW_FLAGS = [f for a in SLOW_AXES for f in ("--axis", a)] + [
    "--transient",
    "250",
    "--periods",
    "250",
    "--max-periods",
    "250",
    "--chunk-points",
    "2",
]


def _identical(a, b):
    xr.testing.assert_identical(open_atlas(a).load(), open_atlas(b).load())


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    d = tmp_path_factory.mktemp("serial")
    return {"small": run_atlas(SMALL, d / "small.zarr"), "slow": run_atlas(SLOW, d / "slow.zarr")}


@pytest.fixture(scope="module")
def client():
    with dask_client(workers=2, log=None) as c:
        yield c


def test_spec_chunks_cover_the_grid_once():
    spec = AtlasSpec(axes=[parse_axis("h=0.2:1:5"), parse_axis("nu=0:0.6:4"), parse_axis("rho=1,2,3")], chunk_points=7)
    assert spec.shape == (5, 4, 3)
    assert spec.chunk_shape == (1, 2, 3)  # last axes whole first, at most 7 points
    seen = np.zeros(spec.shape, dtype=int)
    for i in range(spec.n_chunks):
        seen[tuple(spec.chunk_region(i).values())] += 1
    assert (seen == 1).all()
    y0 = AtlasSpec(axes=[parse_axis("h=1,2")], starts=4, seed=3).start_states()
    assert y0.shape == (4, 4) and y0[0].tolist() == [-math.pi / 3, 0, 0, 0]
    assert (np.abs(y0[1:, 0]) <= math.pi / 2).all() and (y0[:, 2] == 0).all()


def test_attractor_count():
    a = np.array([[0.1, 0.0, 0.0], [0.2, 0.0, 0.0]] * 5)  # a period-2 orbit
    shifted = a[1:]  # the same orbit reached at the other phase
    other = a + 1.0
    assert _attractors([a, shifted], 1e-4) == (1, 1.0)
    assert _attractors([a, other, shifted, None], 1e-4) == (3, 0.5)


@pytest.mark.slow
def test_serial_store_holds_the_analysis_values(serial):
    ds = open_atlas(serial["small"]).load()
    assert ds["done"].all()
    assert ds["class"].attrs["labels"] == list(LABELS)
    assert ds.attrs["fixed"]["omega"] == 1.7 and ds.attrs["settings"]["starts"] == 2
    assert set(ds.attrs["versions"]) >= {"dask", "distributed", "xarray", "zarr", "numba", "mujoco"}
    # the same points through analysis.settle on the kernel give the same values
    rules = SettleRules(block=20, max_periods=80)
    for exc in ("motor_angle", "torque"):
        for nu in ds["nu"].values:
            cases = [make_case({"h": float(h), "nu": float(nu)}, excitation_mode=exc) for h in ds["h"].values]
            y0 = np.tile([-math.pi / 3, 0, 0, 0], (len(cases), 1))
            res = settle(block_advance(cases), y0, 20, [2 * math.pi / 1.7] * len(cases), rules, coords=[0, 1, 3])
            sl = ds.sel(nu=nu, excitation=exc)
            assert list(point_labels(sl)) == [f"period-{r.period}" if r.cls == "periodic" else r.cls for r in res]
            np.testing.assert_array_equal(sl["periods_used"].values, [r.periods_used for r in res])
            np.testing.assert_array_equal(sl["lyapunov"].values, [r.lyapunov for r in res])
            np.testing.assert_array_equal(sl["lyapunov_lo"].values, [r.lyapunov_lo for r in res])
            np.testing.assert_array_equal(sl["first_liftoff"].values, [r.first_liftoff for r in res])
            np.testing.assert_array_equal(sl["theta_section"].values, [r.last[-16:, 0] for r in res])
            np.testing.assert_array_equal(
                sl["progression"].values, [(r.last[-1, 2] - r.start[2]) / (r.periods_used - 20) for r in res]
            )
    # the settled orbit leaves the floor where its smallest normal force is not positive
    labels = point_labels(ds)
    left = labels == "left-floor"
    assert left.any() and (~left).any()
    assert ((ds["min_normal_force"].values <= 0) == left).all()
    assert np.isfinite(ds["first_liftoff"].values[left]).all()
    assert set(np.unique(ds["periods_used"].values)) <= {40, 60, 80, 100}  # transient + whole blocks
    assert ((ds["attractors"] >= 1) & (ds["basin_fraction"] > 0) & (ds["basin_fraction"] <= 1)).all()


@pytest.mark.slow
def test_local_cluster_equals_serial(serial, client, tmp_path):
    run_atlas(SMALL, tmp_path / "a.zarr", client=client)
    _identical(tmp_path / "a.zarr", serial["small"])
    # a chunk split over tasks (strided shares, here 1 point each) is written as computed whole
    run_atlas(SMALL, tmp_path / "b.zarr", client=client, task_points=1)
    _identical(tmp_path / "b.zarr", serial["small"])


@pytest.mark.slow
def test_killed_worker_atlas_completes_identical(serial, client, tmp_path):
    pids = client.run(os.getpid)
    written = []

    def progress(n):
        written.append(n)
        if len(written) == 1:  # one chunk in: kill a worker that is busy with others
            os.kill(next(iter(pids.values())), signal.SIGKILL)

    run_atlas(SLOW, tmp_path / "k.zarr", client=client, progress=progress)
    assert len(written) == SLOW.n_chunks
    client.wait_for_workers(2, timeout=60)
    assert set(client.run(os.getpid).values()) != set(pids.values())  # the nanny started a new worker
    _identical(tmp_path / "k.zarr", serial["slow"])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def real_cluster():
    """`dask scheduler` and one `dask worker`, separate processes on 127.0.0.1."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs = [
        subprocess.Popen(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet
        )
    ]
    procs.append(
        subprocess.Popen(
            [
                str(DASK),
                "worker",
                address,
                "--host",
                "127.0.0.1",
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--death-timeout",
                "60",
            ],
            **quiet,
        )
    )
    try:
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(1, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def _done_points(store):
    """Points marked done in the store, or None while it cannot be read (not created yet)."""
    import zarr

    try:
        return int(np.asarray(zarr.open_array(Path(store) / "done", mode="r")[...]).sum())
    except Exception:
        return None


def _start_and_stop(args, store, after_points, sig, env=None):
    """Start scripts/atlas.py, send `sig` once `after_points` more points are in the store."""
    before = _done_points(store) or 0
    # SIGINT's default action back in the child: a shell that runs the suite in the background
    # starts it with SIGINT ignored, and Python then never raises KeyboardInterrupt
    p = subprocess.Popen(
        [sys.executable, str(SCRIPT), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 300  # only a loaded machine takes long: the loop ends at the points
    while p.poll() is None and time.time() < deadline:
        n = _done_points(store)
        if n is not None and n >= before + after_points:
            break
        time.sleep(0.02)
    p.send_signal(sig)
    out, err = p.communicate(timeout=60)
    return p.returncode, err


@pytest.mark.slow
def test_real_cluster_interrupted_client_resumes_identical(serial, real_cluster, tmp_path):
    store = tmp_path / "r.zarr"
    args = ["run", *SLOW_FLAGS, "--out", str(store)]
    # 1. the cluster from DASK_SCHEDULER_ADDRESS; Ctrl-C part way
    rc, err = _start_and_stop(args, store, 2, signal.SIGINT, env={**os.environ, "DASK_SCHEDULER_ADDRESS": real_cluster})
    assert rc == 130, err
    assert f"scheduler {real_cluster}" in err and "--resume" in err.splitlines()[-1]
    first = _done_points(store)
    assert 0 < first < SLOW.size
    # 2. --scheduler and --resume; the client killed outright part way
    rc, err = _start_and_stop([*args, "--resume", "--scheduler", real_cluster], store, 2, signal.SIGKILL)
    assert rc == -signal.SIGKILL
    assert first < _done_points(store) < SLOW.size
    # 3. --resume finishes it
    r = subprocess.run(
        [sys.executable, str(SCRIPT), *args, "--resume", "--scheduler", real_cluster],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    _identical(store, serial["slow"])
    # the store is never overwritten unasked
    r = subprocess.run(
        [sys.executable, str(SCRIPT), *args, "--scheduler", real_cluster], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--force" in r.stderr


@pytest.mark.slow
def test_mujoco_engine_atlas_agrees_with_kernel_on_period_1(tmp_path):
    axes = [parse_axis("h=0.8,1.0")]
    short = dict(n_transient=30, n_periods=8, max_periods=16)
    ref = open_atlas(run_atlas(AtlasSpec(axes=axes, **short), tmp_path / "k.zarr")).load()
    mj = open_atlas(run_atlas(AtlasSpec(axes=axes, **short, engine="mujoco"), tmp_path / "m.zarr")).load()
    assert list(point_labels(mj)) == list(point_labels(ref)) == ["period-1", "period-1"]
    assert mj.attrs["settings"]["engine"] == "mujoco"
    # the same symmetric orbit (no progression) to within MuJoCo's soft contact
    assert (np.abs(mj["progression"]) < 1e-3).all() and (np.abs(ref["progression"]) < 1e-3).all()
    np.testing.assert_allclose(mj["theta_section"].values[:, -6:], ref["theta_section"].values[:, -6:], atol=0.02)
    np.testing.assert_allclose(mj["min_normal_force"].values, ref["min_normal_force"].values, rtol=0.05)


def test_liftoff_at_start_up_only_is_told_apart_from_a_settled_orbit_off_the_floor(tmp_path):
    # rho 1.8, nu 0.6, omega 1.7 (the paper's): the base lifts off in the second period from
    # h = 1.43, while the settled orbit keeps the floor up to h ~ 1.78
    spec = AtlasSpec(axes=[parse_axis("h=1.2,1.55,2.0")], n_transient=100, n_periods=50, max_periods=100)
    ds = open_atlas(run_atlas(spec, tmp_path / "l.zarr")).load()
    assert list(point_labels(ds)) == ["period-1", "period-1", "left-floor"]
    first = ds["first_liftoff"].values
    assert np.isnan(first[0]) and 1 < first[1] < 3 and np.isfinite(first[2])
    assert ds["min_normal_force"].values[1] > 0 > ds["min_normal_force"].values[2]
    assert liftoff_shares(ds) == {"settled": 1 / 3, "startup": 1 / 3}
    info = atlas_info(tmp_path / "l.zarr")
    assert info["liftoff"] == {"settled": 1 / 3, "startup": 1 / 3}
    assert info["periods_used"]["mean"] == pytest.approx(ds["periods_used"].values.mean())


@pytest.mark.slow
def test_plot_title_names_every_fixed_value_swept_axes_included(tmp_path):
    spec = AtlasSpec(
        axes=[parse_axis("h=0.5,0.9"), parse_axis("omega=1.5,2"), parse_axis("rho=0.5,1"), parse_axis("nu=0.1,0.6")],
        fixed={"mu": 0.02},
        n_transient=10,
        n_periods=10,
        max_periods=10,
        lyapunov=False,
    )
    ds = open_atlas(run_atlas(spec, tmp_path / "t.zarr"))
    at = {"rho": "1", "nu": "0.1"}
    title = slice_title(ds, select_slice(ds, "h", "omega", at), "h", "omega")
    named = dict(item.split(" = ") for item in title.split(", "))
    assert named == {
        "rho": "1",
        "nu": "0.1",
        "mu": "0.02",
        "lambda": "10",  # as a reader writes it, not the code's lambda_
        "excitation": "motor_angle",
        "normal force": "newtonian",
    }
    png = tmp_path / "t.png"
    plot_slice(ds, "h", "omega", at, png)
    assert png.stat().st_size > 5000
