"""Input checks shared by the library and the scripts: each refuses a bad value with one
`ValueError` that names it, and returns the value converted.

The number checkers take the value by keyword, so the keyword is the name in the message:

    theta0 = checks.finite(theta0=theta0)                  # "theta0 must be a finite number, got nan"
    start, stop = checks.finite(**{"--start": a, "--stop": b})
    n = checks.integer(cycles=n, minimum=1)

`check_memory` refuses a run whose arrays would not fit in the memory available now, with
a message that says how much it would need; `check_disk` the same for disk space,
`check_duration` a run whose compiled steps would take longer than `MAX_RUN_S`, and
`check_workers` a number of local processes above the core count.

`RANGES` is the one table of the ranges of every numeric flag of the scripts and every
`Params` field (with the Eq. 6 / Eq. 7 groups): `in_range(name, value)` refuses a value
outside its row with the row's reason, and `flag_reference()` returns the table as rows
for the documentation's flag reference.
"""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Collection, Iterable
from dataclasses import dataclass
from numbers import Integral, Real
from pathlib import Path
from typing import Any

__all__ = [
    "finite",
    "positive",
    "non_negative",
    "integer",
    "one_of",
    "instance",
    "name_values",
    "no_conflicts",
    "available_memory",
    "check_memory",
    "check_disk",
    "check_duration",
    "estimate_seconds",
    "format_duration",
    "KERNEL_STEPS_PER_S",
    "MAX_RUN_S",
    "format_bytes",
    "cores",
    "check_threads",
    "check_workers",
    "Range",
    "RANGES",
    "in_range",
    "check_params",
    "flag_reference",
]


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


def finite(**values: object) -> Any:
    """Each value as a float; refuses NaN, +-inf, bools and non-numbers.

    Returns the float for one keyword, a tuple (in keyword order) for several."""
    return _one_or_many(values, _finite)


def positive(*, allow_inf: bool = False, **values: object) -> Any:
    """Each value as a finite float > 0 (see `finite`); with `allow_inf`, +inf passes too."""

    def check(name, value):
        value = (
            float(value) if allow_inf and not isinstance(value, bool) and value == math.inf else _finite(name, value)
        )
        if value <= 0:
            raise ValueError(f"{name} must be positive, got {value!r}")
        return value

    return _one_or_many(values, check)


def non_negative(**values: object) -> Any:
    """Each value as a finite float >= 0 (see `finite`)."""

    def check(name, value):
        value = _finite(name, value)
        if value < 0:
            raise ValueError(f"{name} must be >= 0, got {value!r}")
        return value

    return _one_or_many(values, check)


def integer(*, minimum: int | None = None, maximum: int | None = None, **values: object) -> Any:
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


def one_of(choices: Iterable[object], **values: object) -> Any:
    """Each value, which must be one of `choices` (compared with ==; bools are not numbers)."""
    choices = tuple(choices)

    def check(name, value):
        if isinstance(value, bool) != any(isinstance(c, bool) for c in choices) or value not in choices:
            raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
        return value

    return _one_or_many(values, check)


def instance(kind: type | tuple[type, ...], **values: object) -> Any:
    """Each value, which must be an instance of `kind` (a type or tuple of types)."""

    def check(name, value):
        if not isinstance(value, kind):
            want = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
            raise ValueError(f"{name} must be a {want}, got {type(value).__name__}")
        return value

    return _one_or_many(values, check)


def name_values(
    flag: str,
    items: Iterable[str],
    *,
    names: Collection[str] | None = None,
    kind: type | dict[str, type] = float,
    form: str = "NAME=VALUE",
) -> dict:
    """The `NAME=VALUE` items given to `flag` as {NAME: VALUE}, VALUE converted (the one
    reader of NAME=VALUE lists: flags, and the library's axis specs); a NAME given twice is
    refused (which one was meant?).

    Args:
        flag: the flag, for the messages (e.g. "--param").
        items: the strings given to it.
        names: the NAMEs allowed (None: any, left for the caller to check).
        kind: the VALUE's type (float, int, str, ...), or a mapping from NAME to type.
        form: the item's form, for the message (e.g. "NAME=START:STOP:NUM").

    Raises:
        ValueError: `flag 'item': expected NAME=VALUE[ with NAME one of ...]`,
            `flag 'item': 'value' is not a number` (an int, ...), or `flag 'item': NAME is
            given twice (...)`.
    """
    out: dict[str, Any] = {}
    first: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or (names is not None and name not in names):
            allowed = "" if names is None else f" with NAME one of {', '.join(names)}"
            raise ValueError(f"{flag} {item!r}: expected {form}{allowed}")
        if name in first:
            raise ValueError(f"{flag} {item!r}: {name} is given twice ({first[name]!r} before); give it once")
        first[name] = item
        convert = kind[name] if isinstance(kind, dict) else kind
        try:
            out[name] = convert(value)
        except ValueError:
            what = "number" if convert is float else convert.__name__
            raise ValueError(f"{flag} {item!r}: {value!r} is not a {what}") from None
    return out


#: Eq. 6 groups and the field each one sets (`Params.replace`): giving both is a conflict.
_GROUP_FIELD = {"lambda_": "M", "rho": "k", "nu": "c"}


def no_conflicts(flag: str, given: dict) -> dict:
    """`given` ({NAME: VALUE} of `flag`), refused if it sets an Eq. 6 group and the field
    the group fixes (rho and k, nu and c, lambda_ and M): one of them would be dropped.

    Raises:
        ValueError: "<flag> rho and k: rho fixes k (...); give one of them"."""
    for group, field in _GROUP_FIELD.items():
        if group in given and field in given:
            raise ValueError(
                f"{flag} {group}={given[group]!r} and {field}={given[field]!r}: {group} fixes {field} "
                f"(Eq. 6), so one of them would be dropped; give one of them"
            )
    return given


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
        raise ValueError(
            f"{what} would need {format_bytes(nbytes)} of memory, more than the "
            f"{format_bytes(avail)} available" + (f"; {hint}" if hint else "")
        )


def check_disk(nbytes: float, folder: str | os.PathLike, what: str, hint: str = "") -> None:
    """Refuse work whose output needs more than the free space of `folder` (or of the
    nearest existing folder above it), as `check_memory`."""
    where = Path(os.path.abspath(folder))
    while not where.exists():
        where = where.parent
    free = shutil.disk_usage(where).free
    if nbytes > free:
        raise ValueError(
            f"{what} would need {format_bytes(nbytes)} of disk, more than the {format_bytes(free)} "
            f"free in {str(where)!r}" + (f"; {hint}" if hint else "")
        )


#: RK4 steps of the numba kernel per second and thread (located stick-slip switches
#: included), an upper estimate on this project's 2-core machine (measured 2-3e6): so a
#: duration estimated from it is a lower bound.
KERNEL_STEPS_PER_S = 5e6

#: The longest run a command starts [s] (a week): beyond it a run is refused up front.
MAX_RUN_S = 7 * 86400.0


def format_duration(seconds: float) -> str:
    """`seconds` in the largest fitting unit, e.g. '40 s', '25 min', '3.2 h', '8.1 days'."""
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.2g} {unit}" if seconds < 10 * size else f"{seconds / size:.0f} {unit}"
    return f"{seconds:.0f} s"


def estimate_seconds(steps: float, threads: int) -> float:
    """The least time [s] `steps` kernel steps take on `threads` threads (`KERNEL_STEPS_PER_S`)."""
    return steps / (KERNEL_STEPS_PER_S * max(1, threads))


def check_duration(seconds: float, what: str, hint: str = "") -> None:
    """Refuse, before it starts, work estimated to take longer than `MAX_RUN_S`.

    Args:
        seconds: the estimate [s] (e.g. `estimate_seconds`).
        what: the work, as the start of the message.
        hint: how to make it shorter, appended after a semicolon.

    Raises:
        ValueError: "<what> would take at least <T> on this machine, more than the <cap> a
            run may take[; <hint>]".
    """
    if seconds > MAX_RUN_S:
        raise ValueError(
            f"{what} would take at least {format_duration(seconds)} on this machine, more than the "
            f"{format_duration(MAX_RUN_S)} a run may take" + (f"; {hint}" if hint else "")
        )


def cores() -> int:
    """The cores this process may run on (its CPU affinity, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


#: Memory one local worker process takes once it has imported the package and its engines
#: (MuJoCo, numba, numpy) [bytes]; an upper estimate.
WORKER_BYTES = 300 * 2**20


def check_threads(threads: int | None, flag: str = "--threads") -> int:
    """`threads` in this process (None: one per core), refused above the core count."""
    n = cores()
    if threads is None:
        return n
    threads = integer(**{flag: threads}, minimum=1)
    if threads > n:
        raise ValueError(f"{flag} {threads} is more than the {n} cores of this machine; give at most {n}")
    return threads


def check_workers(workers: int | None, flag: str = "--workers") -> int:
    """`workers` local processes (None: one per core), refused above the core count (more
    processes than cores only slow every one down) or beyond the memory available."""
    if workers is None:
        return cores()
    workers = check_threads(workers, flag)
    check_memory(
        workers * WORKER_BYTES,
        f"{flag} {workers} ({workers} processes of about {format_bytes(WORKER_BYTES)})",
        "use fewer workers",
    )
    return workers


# --- the table of ranges ---------------------------------------------------------------------


@dataclass(frozen=True)
class Range:
    """The values a flag or a parameter may take: low <= value <= high (low excluded when
    `open_low`), an integer if `integer`; `unit` and `why` (what the bounds protect) are
    part of the refusal and of the flag reference."""

    low: float
    high: float
    integer: bool = False
    open_low: bool = False
    unit: str = ""
    why: str = ""

    def text(self) -> str:
        def fmt(v):
            return str(int(v)) if self.integer else f"{v:g}"

        lo = "(" if self.open_low else "["
        return f"{lo}{fmt(self.low)}, {fmt(self.high)}]" + (f" {self.unit}" if self.unit else "")


_CONTACT = "MuJoCo's soft floor contact (and the step) cannot carry or resolve a robot beyond it"
_ONE_RUN = "one run's record must fit in memory and finish in hours"
#: Every numeric flag of the scripts and every `Params` field, by name (a flag with its
#: dashes; a parameter by its field name, used for --param, --fixed, --axis and sweeps).
RANGES = {
    # the robot (SI units, SPEC "Parameters") and the Eq. 6 / 7 groups
    "M": Range(1e-3, 100, unit="kg", why=f"base mass; {_CONTACT}"),
    "m": Range(1e-3, 10, unit="kg", why=f"ball mass; {_CONTACT}"),
    "l": Range(0.01, 10, unit="m", why=f"rod length; {_CONTACT}"),
    "g": Range(0.1, 100, unit="m/s^2", why=f"gravity, about 0.01 g to 10 g; {_CONTACT}"),
    "mu": Range(0, 2, why="Coulomb friction coefficient of the base on the floor"),
    "k": Range(0, 1e4, unit="N m/rad", why="joint stiffness; stiffer joints need steps below MuJoCo's timestep"),
    "c": Range(0, 1e3, unit="N m s/rad", why="joint damping; stiffer damping needs steps below MuJoCo's timestep"),
    "lambda_": Range(0.01, 1e4, why=f"mass ratio M / m; {_CONTACT}"),
    "rho": Range(0, 1e4, why="rho = k / (m g l); beyond it the integrators' step cannot resolve the joint"),
    "nu": Range(0, 100, why="nu = c / (m l^2 omega_n); beyond it the integrators' step cannot resolve the joint"),
    "h": Range(0, 10, open_low=True, unit="rad", why="excitation amplitude (a few turns at most)"),
    "omega": Range(0, 100, open_low=True, why="excitation frequency Omega / omega_n; faster needs finer steps"),
    # run_cycle.py, render_video.py
    "--cycles": Range(1, 10_000, integer=True, why=_ONE_RUN),
    "--fps": Range(0, 240, open_low=True, unit="1/s", why="frames per second of a video"),
    "--width": Range(2, 4096, integer=True, unit="px", why="MuJoCo's off-screen buffer and h264's frame size"),
    "--height": Range(2, 4096, integer=True, unit="px", why="MuJoCo's off-screen buffer and h264's frame size"),
    # crossval.py
    "--periods (crossval)": Range(0, 10_000, open_low=True, why=_ONE_RUN),
    # bifurcation.py, atlas.py
    "--num": Range(1, 100_000, integer=True, why="values of one sweep"),
    "--omega-num": Range(1, 10_000, integer=True, why="omega values of a map"),
    "--transient": Range(0, 1_000_000, integer=True, why="excitation periods discarded"),
    "--periods": Range(2, 1_000_000, integer=True, why="excitation periods sampled (bifurcation.py)"),
    "--periods (atlas)": Range(
        8,
        1_000_000,
        integer=True,
        why="periods per classification block; the period test needs room for period-k orbits",
    ),
    "--max-periods": Range(8, 10_000_000, integer=True, why="the atlas's cap on periods after the transient"),
    "--steps-per-period": Range(8, 65_536, integer=True, why="the kernel's RK4 steps per period"),
    "--starts": Range(1, 1000, integer=True, why="initial states per atlas point"),
    "--chunk-points": Range(1, 100_000, integer=True, why="grid points per task and Zarr chunk"),
    "--connect-timeout": Range(0, 3600, open_low=True, unit="s", why="how long to try to reach --scheduler"),
    "--axis NUM": Range(1, 100_000, integer=True, why="values of one atlas axis"),
    "atlas points": Range(
        1, 100_000_000, integer=True, why="grid points of one atlas (the product of the --axis sizes)"
    ),
    # optimize_gait.py
    "--budget": Range(1, 1_000_000, integer=True, why="evaluations per optimisation"),
    "--restarts": Range(1, 1000, integer=True, why="BIPOP-CMA-ES restarts per search"),
    "--knots": Range(3, 64, integer=True, why="spline knots of a periodic gait"),
    "--torque-limit": Range(0, 100, open_low=True, unit="N m", why="bound on |motor torque|"),
    "--max-motor-speed": Range(0, 10_000, open_low=True, unit="rad/s", why="bound on the motor's |speed|"),
    # several scripts
    "--seed": Range(0, 2**32 - 1, integer=True, why="random seed (numpy's SeedSequence takes 32-bit words)"),
    "--workers": Range(1, 4096, integer=True, why="local worker processes: at most one per core (checked as well)"),
}


def in_range(name: str, value: Any, *, label: str | None = None) -> Any:
    """`value` checked against `RANGES[name]` (converted: an int or a float).

    label: how the message names the value (default `name`; e.g. "--param g").

    Raises:
        ValueError: "<label> = <value> is out of range: <range> (<why>)"; not a number: as
            `finite` (or `integer`).
    """
    r = RANGES[name]
    label = label or name
    if r.integer:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        value = integer(**{label: value})
    else:
        value = finite(**{label: value})
    if not ((value > r.low if r.open_low else value >= r.low) and value <= r.high):
        raise ValueError(
            f"{label} = {value!r} is out of range: {'an integer in ' if r.integer else ''}{r.text()} ({r.why})"
        )
    return value


def check_params(params: Any, label: str = "--param") -> None:
    """Refuse a `Params` (any object with the fields M m l g mu k c and a `nondimensional()`)
    with a field or an Eq. 6 group outside `RANGES`, before a model is built."""
    nd = params.nondimensional()
    for name in ("M", "m", "l", "g", "mu", "k", "c"):
        in_range(name, getattr(params, name), label=f"{label} {name}".strip())
    for name in ("lambda_", "rho", "nu"):
        in_range(name, getattr(nd, name), label=f"{label} {name}".strip())


def flag_reference() -> list[dict]:
    """The table of ranges as rows {'name', 'range', 'unit', 'integer', 'low', 'high', 'why'}
    (for the documentation's flag reference)."""
    return [
        {"name": n, "range": r.text(), "unit": r.unit, "integer": r.integer, "low": r.low, "high": r.high, "why": r.why}
        for n, r in RANGES.items()
    ]
