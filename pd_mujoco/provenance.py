"""Where a result came from: the command, commit, date and machine, for a run's summary.

    summary["provenance"] = provenance("crossval.py", argv)

`pd_mujoco.studies.pages.provenance_block` prints this block at the top of every results
page, so a page says how its numbers were obtained.
"""

from __future__ import annotations

import datetime
import os
import platform
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["provenance", "command_name", "git_commit", "machine"]

#: Packages whose versions a run records.
VERSIONED = ("pd_mujoco", "mujoco", "numpy", "scipy", "numba")


def git_commit(where: Path | None = None) -> str:
    """The checkout's commit (40 hex digits), "+ uncommitted changes" when tracked files
    differ from it; "unknown (not a git checkout)" for an installed package."""
    where = Path(__file__).resolve().parent if where is None else Path(where)
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return "unknown (not a git checkout)"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=where,
            capture_output=True,
            text=True,
            timeout=30,
        ).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        return "unknown (git not available)"
    return head.stdout.strip() + (" + uncommitted changes" if dirty else "")


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gib() -> float | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        return None


def machine() -> str:
    """One line: OS, CPU model, logical CPUs, memory, Python."""
    mem = _memory_gib()
    parts = [f"{platform.system()} {platform.machine()}", _cpu_model(), f"{os.cpu_count()} CPUs"]
    if mem is not None:
        parts.append(f"{mem:.0f} GiB")
    return ", ".join(parts + [f"Python {platform.python_version()}"])


def _versions() -> dict:
    out: dict[str, str | None] = {}
    for name in VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _entry_point(script: str) -> str:
    """The installed command of scripts/<script>: "run_cycle.py" -> "pd-run-cycle"."""
    return "pd-" + script.removesuffix(".py").replace("_", "-")


def command_name(prog: str) -> str:
    """The name the running command was started by, for its usage lines, errors and
    provenance: `prog` ("run_cycle.py", or with a sub-command "optimize_gait.py check"),
    its first word replaced by the installed entry point ("pd-run-cycle") when that is
    what the process runs (`sys.argv[0]`)."""
    script, _, rest = prog.partition(" ")
    entry = _entry_point(script)
    if script.endswith(".py") and sys.argv and Path(sys.argv[0]).name == entry:
        return f"{entry} {rest}".strip()
    return prog


def provenance(prog: str, argv: list[str] | None = None) -> dict:
    """{"command", "commit", "date", "machine", "versions"} of this run.

    Args:
        prog: the script's file name, e.g. "crossval.py"; the command reads
            "python scripts/<prog> <argv>", or "pd-crossval <argv>" when the installed
            command runs (`command_name`).
        argv: the script's arguments (None: `sys.argv[1:]`, as `main(argv=None)` reads them).
    """
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    name = command_name(prog)
    return {
        "command": shlex.join([name, *argv] if name != prog else ["python", f"scripts/{prog}", *argv]),
        "commit": git_commit(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": machine(),
        "versions": _versions(),
    }
