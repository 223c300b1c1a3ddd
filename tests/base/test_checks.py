"""pd_mujoco.checks: keyword checkers that name the bad value, and the memory estimate check."""

import math

import numpy as np
import pytest

from pd_mujoco import checks


def test_finite_names_the_keyword_and_converts():
    assert checks.finite(theta0=np.float32(0.5)) == 0.5 and type(checks.finite(theta0=1)) is float
    assert checks.finite(a=1, b=2.5) == (1.0, 2.5)
    for bad in (math.nan, math.inf, -math.inf, "1", None, True):
        with pytest.raises(ValueError, match="theta0 must be a finite number"):
            checks.finite(theta0=bad)
    with pytest.raises(ValueError, match="--start must be a finite number, got nan"):
        checks.finite(**{"--stop": 1.0, "--start": math.nan})


def test_positive_non_negative_and_integer_bounds():
    assert checks.positive(dt=1e-3) == 1e-3
    with pytest.raises(ValueError, match="dt must be positive, got 0.0"):
        checks.positive(dt=0)
    assert checks.non_negative(mu=0) == 0.0
    with pytest.raises(ValueError, match="mu must be >= 0, got -0.1"):
        checks.non_negative(mu=-0.1)
    assert checks.integer(n=np.int64(3), minimum=1) == 3
    for bad in (0, 11):
        with pytest.raises(ValueError, match="n must be an integer >= 1 and <= 10"):
            checks.integer(n=bad, minimum=1, maximum=10)
    for bad in (2.0, True, "2"):
        with pytest.raises(ValueError, match="n must be an integer, got"):
            checks.integer(n=bad)
    with pytest.raises(TypeError):
        checks.finite()


def test_check_memory_refuses_what_does_not_fit_and_says_how_much():
    avail = checks.available_memory()
    assert avail > 0
    checks.check_memory(avail // 2, "half")
    with pytest.raises(
        ValueError, match=r"^a big run would need 1 PiB of memory, more than the .* available; shrink it$"
    ):
        checks.check_memory(2**50, "a big run", "shrink it")


def test_format_bytes():
    assert [checks.format_bytes(n) for n in (512, 1536, 150 * 2**30, 160 * 2**40)] == [
        "512 B",
        "1.5 KiB",
        "150 GiB",
        "160 TiB",
    ]


def test_the_table_of_ranges_refuses_outside_and_names_the_reason():
    assert checks.in_range("--cycles", 3) == 3 and checks.in_range("g", 9.81) == 9.81
    assert checks.in_range("--num", 5.0) == 5  # a whole float is an integer
    with pytest.raises(ValueError, match=r"^--fps = 1000000000.0 is out of range: \(0, 240\] 1/s \(frames"):
        checks.in_range("--fps", 1e9)
    with pytest.raises(ValueError, match=r"^--param g = 100000.0 is out of range: \[0.1, 100\] m/s\^2 .*contact"):
        checks.in_range("g", 1e5, label="--param g")
    with pytest.raises(ValueError, match=r"^h = 0.0 is out of range"):
        checks.in_range("h", 0.0)  # open at 0
    with pytest.raises(ValueError, match="must be a finite number, got nan"):
        checks.in_range("--connect-timeout", math.nan)
    with pytest.raises(ValueError, match="must be an integer"):
        checks.in_range("--restarts", 2.5)


def test_every_params_field_and_group_has_a_range_and_the_paper_robot_is_inside():
    from pd_mujoco import Params
    from pd_mujoco.params import NONDIMENSIONAL_FIELDS, PARAM_FIELDS

    assert set(PARAM_FIELDS + NONDIMENSIONAL_FIELDS + ("h", "omega")) <= set(checks.RANGES)
    checks.check_params(Params.paper())
    with pytest.raises(ValueError, match=r"^Params.lambda_ = 0.005 is out of range"):
        Params.paper().replace(M=0.005, m=1.0)  # both masses within theirs: refused at construction


def test_the_flag_reference_is_the_table():
    rows = checks.flag_reference()
    assert [r["name"] for r in rows] == list(checks.RANGES)
    assert all(r["why"] and r["range"].startswith(("[", "(")) for r in rows)


def test_the_atlas_block_row_starts_at_the_settle_rules_smallest_block():
    from pd_mujoco.analysis import settle

    assert checks.RANGES["--periods (atlas)"].low == settle.MIN_BLOCK
    with pytest.raises(ValueError, match=r"^--periods = 7 is out of range: an integer in \[8, "):
        checks.in_range("--periods (atlas)", settle.MIN_BLOCK - 1, label="--periods")
    assert checks.in_range("--periods (atlas)", settle.MIN_BLOCK) == settle.MIN_BLOCK


def test_workers_above_the_cores_are_refused_and_none_means_one_per_core():
    n = checks.cores()
    assert checks.check_workers(None) == n and checks.check_workers(1) == 1
    with pytest.raises(
        ValueError, match=rf"^--workers 100000 is more than the {n} cores of this machine; give at most {n}$"
    ):
        checks.check_workers(100000)
    with pytest.raises(ValueError, match="--workers must be an integer"):
        checks.check_workers(0)


def test_check_disk_refuses_what_does_not_fit(tmp_path):
    checks.check_disk(1, tmp_path / "not" / "yet", "a small store")
    with pytest.raises(
        ValueError, match=r"^a big store would need 1 EiB|^a big store would need .* of disk, more than"
    ):
        checks.check_disk(2**60, tmp_path, "a big store")
