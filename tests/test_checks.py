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
    with pytest.raises(ValueError, match=r"^a big run would need 1 PiB of memory, more than the .* available; shrink it$"):
        checks.check_memory(2**50, "a big run", "shrink it")


def test_format_bytes():
    assert [checks.format_bytes(n) for n in (512, 1536, 150 * 2**30, 160 * 2**40)] == \
        ["512 B", "1.5 KiB", "150 GiB", "160 TiB"]
