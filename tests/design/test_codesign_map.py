"""The joint map's store (pd_mujoco.design.joint_map): named dimensions, one value per cell
and design, an interrupted map resumed equals one run straight through, a damaged cell is
computed again."""

import shutil

import numpy as np
import pytest

from pd_mujoco.design.joint_map import (
    JointMapSpec,
    compute_map,
    create_store,
    done_cells,
    map_cell,
    open_map,
    stored_spec,
)

# a 2 x 2 map of the parallel design, tiny searches: every path of the store (about 30 s
# on an idle core; slow)
SPEC = JointMapSpec(designs=("viscoelastic",), cells=2, span=1.5, budget=12)
VARIABLES = ("speed", "speed_a", "speed_b", "converged", "cost_of_transport", "period_s", "gait", "done")


@pytest.fixture(scope="module")
def straight_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("straight") / "map.zarr"
    create_store(path, SPEC)
    assert compute_map(SPEC, path) == 4
    return path


@pytest.fixture(scope="module")
def straight(straight_path):
    return open_map(straight_path)


@pytest.mark.slow
def test_store_has_named_dimensions_and_every_cell(straight, straight_path):
    ds = straight
    assert stored_spec(straight_path) == SPEC
    assert ds["speed"].dims == ("design", "k", "c") and ds["gait"].dims == ("design", "k", "c", "parameter")
    assert np.allclose(ds["k"].values, SPEC.k_values) and np.allclose(ds["c"].values, SPEC.c_values)
    assert ds["k"].attrs["units"] == "N m/rad" and ds["speed"].attrs["units"] == "m/s"
    assert bool(ds["done"].all())
    # the speed is the faster search's; converged says whether the two agree within 1 %
    a, b, s = (ds[n].values for n in ("speed_a", "speed_b", "speed"))
    assert np.allclose(s, np.fmax(a, b), equal_nan=True)
    agree = np.isfinite(a) & np.isfinite(b) & (np.abs(a - b) <= 0.01 * np.fmax(a, b))
    assert np.array_equal(ds["converged"].values, agree)


@pytest.mark.slow
def test_interrupted_map_resumed_equals_one_run_straight(straight, tmp_path):
    path = tmp_path / "map.zarr"
    create_store(path, SPEC)

    def stop_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        compute_map(SPEC, path, progress=stop_after_two)
    assert len(done_cells(path, SPEC)) == 2
    compute_map(SPEC, path)
    resumed = open_map(path)
    for name in VARIABLES:
        assert np.array_equal(resumed[name].values, straight[name].values, equal_nan=True), name


@pytest.mark.slow
def test_a_damaged_cell_is_computed_again(straight, tmp_path):
    path = tmp_path / "map.zarr"
    create_store(path, SPEC)
    compute_map(SPEC, path)
    (path / "speed" / "0.1.1").write_bytes(b"\x00garbage")  # a truncated chunk of one cell
    assert set(done_cells(path, SPEC)) == {("viscoelastic", 0, 0), ("viscoelastic", 0, 1), ("viscoelastic", 1, 0)}
    compute_map(SPEC, path)
    assert np.array_equal(open_map(path)["speed"].values, straight["speed"].values, equal_nan=True)


@pytest.mark.slow
def test_a_cell_starts_from_its_neighbours_gait(straight):
    """Cell (1, 1) of the 2 x 2 map (centre (1, 1)) has no neighbour: the library's; cell
    (0, 0) starts from (1, 0) and (0, 1), whose stored gaits give its result again."""
    ds = straight
    gaits = ds["gait"].sel(design="viscoelastic").values
    cell = map_cell(SPEC, "viscoelastic", 0, 0, [gaits[1, 0], gaits[0, 1]])
    assert np.array_equal([cell["speed"]], [ds["speed"].values[0, 0, 0]], equal_nan=True)
    assert np.array_equal(cell["gait"], gaits[0, 0], equal_nan=True)


def test_open_map_refuses_what_is_not_a_map(tmp_path):
    with pytest.raises(ValueError, match="no joint map"):
        open_map(tmp_path / "missing.zarr")
    (tmp_path / "plain").mkdir()
    with pytest.raises(ValueError, match="not a joint map"):
        open_map(tmp_path / "plain")
    shutil.rmtree(tmp_path / "plain")
