"""What a run will take of this machine, checked before it starts: memory (`check_memory`),
disk (`check_disk`), time (`check_duration`, from compiled steps at `KERNEL_STEPS_PER_S`)
and cores (`check_threads`, `check_workers`); each refusal says how much it would need."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from .values import integer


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
