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

The checks live in three modules, by what they check: `values` (one value: finite,
positive, an integer, one of a set, ...), `budgets` (what a run will take of this machine:
memory, disk, time, cores) and `ranges` (the table of ranges); this package's namespace is
where callers take them from (`checks.finite`, `checks.in_range`, ...).
"""

from .budgets import (
    KERNEL_STEPS_PER_S,
    MAX_RUN_S,
    WORKER_BYTES,
    available_memory,
    check_disk,
    check_duration,
    check_memory,
    check_threads,
    check_workers,
    cores,
    estimate_seconds,
    format_bytes,
    format_duration,
)
from .ranges import RANGES, Range, check_params, flag_reference, in_range
from .values import finite, instance, integer, name_values, no_conflicts, non_negative, one_of, positive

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
    "WORKER_BYTES",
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
