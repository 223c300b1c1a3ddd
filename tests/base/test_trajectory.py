import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation
from pd_mujoco.trajectory import CSV_COLUMNS, Trajectory


@pytest.fixture(scope="module")
def traj():
    p = Params.paper()
    e = Excitation()
    return simulate_mujoco(RunSetup(p, duration=0.2), inputs=lambda t: e.inputs(t, p))


def test_rows_are_consistent_instants(traj):
    p = traj.params
    e = Excitation()
    dt = 0.0005  # the model's timestep; inputs are held from each step's midpoint
    u, theta_m, theta_m_dot = e.inputs(traj.t + 0.5 * dt, p)
    np.testing.assert_allclose(traj.theta_m, theta_m, atol=1e-12)
    np.testing.assert_allclose(traj.theta_m_dot, theta_m_dot, atol=1e-12)
    assert np.all(np.diff(traj.t) > 0) and traj.t[0] == 0.0
    assert traj.theta[0] == pytest.approx(-np.pi / 3)


def test_csv_round_trip(traj, tmp_path):
    path = tmp_path / "traj.csv"
    traj.to_csv(path, extra={"theta_d_rad": traj.theta * 0 + 1.0})
    header = path.read_text().splitlines()[0].split(",")
    assert header[:4] == ["t_s", "theta_rad", "theta_dot_rad_per_s", "theta_d_rad"]
    assert set(CSV_COLUMNS.values()) <= set(header)
    back = Trajectory.from_csv(path, traj.params)
    np.testing.assert_allclose(back.x, traj.x, rtol=1e-11, atol=1e-15)
    np.testing.assert_array_equal(back.stick, traj.stick)
    np.testing.assert_array_equal(back.info["columns"]["theta_d_rad"], 1.0)
    assert not list(tmp_path.glob(".*tmp"))


def test_array_round_trip(traj):
    table = traj.as_array()
    assert table.shape == (len(traj), 11)
    back = Trajectory.from_array(table, traj.params, system=traj.system, engine=traj.engine)
    for name in CSV_COLUMNS:
        np.testing.assert_array_equal(getattr(back, name), getattr(traj, name))
    assert back.stick.dtype == bool and (back.system, back.engine) == (traj.system, traj.engine)
    with pytest.raises(ValueError, match=r"shape \(n, 11\)"):
        Trajectory.from_array(table[:, :10], traj.params)


def test_bad_shapes_refused(traj):
    with pytest.raises(ValueError, match="Trajectory.x has 3 samples"):
        Trajectory(**{k: getattr(traj, k)[:4] for k in CSV_COLUMNS if k != "x"}, x=np.zeros(3), params=traj.params)


def _with_normal_force(n):
    n = np.asarray(n, dtype=float)
    z = np.zeros(len(n))
    return Trajectory(
        t=np.arange(len(n)) * 0.5,
        theta=z,
        theta_dot=z,
        x=z,
        x_dot=z,
        u=z,
        theta_m=z,
        theta_m_dot=z,
        normal_force=n,
        friction=z,
        stick=z > 0,
        params=Params.paper(),
    )


def test_liftoff_intervals_run_from_the_first_row_off_to_the_first_row_back():
    tr = _with_normal_force([1, 0, -0.1, 1, 1, 0, 2, 0])
    assert tr.liftoff_intervals.tolist() == [[0.5, 1.5], [2.5, 3.0], [3.5, 3.5]]
    s = tr.liftoff_summary()
    assert s == {"intervals_s": [[0.5, 1.5], [2.5, 3.0], [3.5, 3.5]], "time_off_floor_s": 1.5, "rows_off_floor": 4}
    assert _with_normal_force([1, 2, 3]).liftoff_intervals.shape == (0, 2)
    assert _with_normal_force([0, 0]).liftoff_intervals.tolist() == [[0.0, 0.5]]


def test_divergence_is_metadata_that_windows_keep(traj):
    from pd_mujoco.trajectory import Divergence

    assert traj.divergence is None
    d = Divergence(0.1, "the pendulum rate theta' became NaN")
    traj2 = Trajectory(**{k: getattr(traj, k) for k in CSV_COLUMNS}, params=traj.params, divergence=d)
    assert traj2.window(0.0, 0.05).divergence == d
    assert str(d) == "the simulation diverged at t = 0.1 s: the pendulum rate theta' became NaN"
    assert d.as_dict() == {"time_s": 0.1, "what": "the pendulum rate theta' became NaN"}
