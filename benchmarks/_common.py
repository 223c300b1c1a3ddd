"""What every benchmark shares: its command line, the conditions of a measurement (machine,
load averages, commit, time), rounds that alternate the timed commands (A B A B ..., so
that each sees the same drift of the shared machine's speed), and the saved output
(benchmarks/results/<bench>.json) from which `benchmarks/make_page.py` writes
docs/benchmarks.md.

A saved result is {"bench": name, "conditions": {...}, "figures": [{"name", "value",
"unit", "target", "goal" (">=" or "<="),
"met" (the three null without a target), "load", "note"}, ...]}: each figure carries
the load averages measured right after it.
"""

from __future__ import annotations

import argparse
import atexit
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def parser(doc: str) -> argparse.ArgumentParser:
    """The benchmark's argument parser, its description the module docstring (so `--help`
    prints it and runs nothing); `--no-save` keeps the result out of benchmarks/results."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-save", action="store_true", help="print only; do not write benchmarks/results/<bench>.json")
    return ap


def load() -> list[float]:
    """The 1, 5 and 15 minute load averages, rounded."""
    return [round(v, 2) for v in os.getloadavg()]


def conditions() -> dict:
    """Machine, cores, Python, commit (with "+dirty" for uncommitted changes) and UTC time."""
    root = Path(__file__).resolve().parent.parent

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""

    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    if git("status", "--porcelain", "--untracked-files=no", "--", "pd_mujoco", "benchmarks"):
        commit += "+dirty"
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "machine": f"{cpu}, {os.cpu_count()} cores",
        "python": platform.python_version(),
        "commit": commit,
        "time": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "load_before": load(),
    }


def alternate(runs: dict[str, Callable[[], float]], rounds: int) -> dict[str, list[float]]:
    """Each named measurement (a callable returning a rate or a time) once per round, in
    turn, `rounds` rounds: {name: [value per round]}."""
    out: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            out[name].append(run())
    return out


def median(values: list[float]) -> float:
    s = sorted(values)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def ratios(a: list[float], b: list[float]) -> list[float]:
    """a / b round by round."""
    return [x / y for x, y in zip(a, b)]


def figure(
    name: str,
    value: float,
    unit: str,
    *,
    target: float | None = None,
    note: str = "",
    at_most: bool = False,
    load_at: list[float] | None = None,
) -> dict:
    """One figure with the load averages `load_at` (those measured with it; now if None);
    met: value >= target (<= with at_most)."""
    met = None if target is None else (value <= target if at_most else value >= target)
    goal = None if target is None else ("<=" if at_most else ">=")
    return {
        "name": name,
        "value": value,
        "unit": unit,
        "target": target,
        "goal": goal,
        "met": met,
        "load": load() if load_at is None else load_at,
        "note": note,
    }


def report(bench: str, figures: list[dict], cond: dict, save: bool) -> None:
    """Print the figures with their load averages, and save them unless told not to."""
    print(f"{bench}: {cond['machine']}, commit {cond['commit']}, {cond['time']}, load before {cond['load_before']}")
    for f in figures:
        goal = ""
        if f["target"] is not None:
            goal = f"  target {f['goal']} {f['target']:g}: {'met' if f['met'] else 'NOT met'}"
        print(f"  {f['name']:58s} {f['value']:12.4g} {f['unit']:12s} load {f['load']}{goal}  {f['note']}")
    if save:
        RESULTS.mkdir(exist_ok=True)
        out = {"bench": bench, "conditions": cond, "figures": figures}
        (RESULTS / f"{bench}.json").write_text(json.dumps(out, indent=1) + "\n")


def timed(fn: Callable[[], object]) -> float:
    """Wall seconds of one call."""
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


class _Tee:
    """A stdout that also keeps what is written."""

    def __init__(self, stream):
        self.stream, self.text = stream, []

    def write(self, s: str) -> int:
        self.text.append(s)
        return self.stream.write(s)

    def flush(self) -> None:
        self.stream.flush()


def tee_output(bench: str, save: bool) -> None:
    """For a benchmark that prints its figures as text: keep what it prints and, when the
    process ends, save it as benchmarks/results/<bench>.json ({"bench", "conditions",
    "lines", "load_after"}; no "figures"), unless `save` is False."""
    if not save:
        return
    cond = conditions()
    tee = _Tee(sys.stdout)
    sys.stdout = tee

    def write() -> None:
        sys.stdout = tee.stream
        lines = "".join(tee.text).splitlines()
        RESULTS.mkdir(exist_ok=True)
        out = {"bench": bench, "conditions": cond, "lines": lines, "load_after": load()}
        (RESULTS / f"{bench}.json").write_text(json.dumps(out, indent=1) + "\n")

    atexit.register(write)
