"""Input checks shared by the library and the scripts: each refuses a bad value with one
`ValueError` that names it, and returns the value converted.

The number checkers take the value by keyword, so the keyword is the name in the message:

    theta0 = checks.finite(theta0=theta0)                  # "theta0 must be a finite number, got nan"
    start, stop = checks.finite(**{"--start": a, "--stop": b})
    n = checks.integer(cycles=n, minimum=1)

`check_memory` refuses a run whose arrays would not fit in the memory available now, with
a message that says how much it would need.
"""

from __future__ import annotations

import math
import os
from numbers import Integral, Real

__all__ = ["finite", "positive", "non_negative", "integer", "available_memory", "check_memory", "format_bytes"]


def _one_or_many(values: dict, check):
    if not values:
        raise TypeError("pass at least one NAME=VALUE keyword")
    out = tuple(check(name, value) for name, value in values.items())
    return out[0] if len(out) == 1 else out


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a finite number, got {value!r} ({type(value).__name__})")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


def finite(**values):
    """Each value as a float; refuses NaN, +-inf, bools and non-numbers.

    Returns the float for one keyword, a tuple (in keyword order) for several."""
    return _one_or_many(values, _finite)


def positive(**values):
    """Each value as a finite float > 0 (see `finite`)."""
    def check(name, value):
        value = _finite(name, value)
        if value <= 0:
            raise ValueError(f"{name} must be positive, got {value!r}")
        return value
    return _one_or_many(values, check)


def non_negative(**values):
    """Each value as a finite float >= 0 (see `finite`)."""
    def check(name, value):
        value = _finite(name, value)
        if value < 0:
            raise ValueError(f"{name} must be >= 0, got {value!r}")
        return value
    return _one_or_many(values, check)


def integer(*, minimum: int | None = None, maximum: int | None = None, **values):
    """Each value as an int in [minimum, maximum] (either bound optional); refuses bools,
    floats and non-numbers."""
    def check(name, value):
        if isinstance(value, bool) or not isinstance(value, Integral):
            raise ValueError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
        value = int(value)
        if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
            lo = "" if minimum is None else f">= {minimum}"
            hi = "" if maximum is None else f"<= {maximum}"
            raise ValueError(f"{name} must be an integer {' and '.join(s for s in (lo, hi) if s)}, got {value!r}")
        return value
    return _one_or_many(values, check)


def available_memory() -> int:
    """Bytes of memory available to a new allocation now (Linux `MemAvailable`; elsewhere
    the free physical pages)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def format_bytes(n: float) -> str:
    """`n` bytes in binary units, e.g. '160 TiB', '1.5 GiB', '512 B'."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" or abs(n) >= 100 else f"{n:.3g} {unit}"
        n /= 1024
    raise AssertionError("unreachable")


def check_memory(nbytes: float, what: str, hint: str = "") -> None:
    """Refuse, before allocating, work that needs more than the memory available now.

    Args:
        nbytes: the estimate [bytes].
        what: the work, as the start of the message (e.g. "a 1e+09 s run at 0.0005 s per step").
        hint: how to make it smaller, appended after a semicolon.

    Raises:
        ValueError: "<what> would need <N> of memory, more than the <M> available[; <hint>]".
    """
    avail = available_memory()
    if nbytes > avail:
        raise ValueError(f"{what} would need {format_bytes(nbytes)} of memory, more than the "
                         f"{format_bytes(avail)} available" + (f"; {hint}" if hint else ""))
