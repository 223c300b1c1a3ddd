"""Markdown pieces every results page uses: numbers, tables, figures, provenance."""

from __future__ import annotations

import math
import os
import shlex
from pathlib import Path

from .record import Run

__all__ = ["num", "cms", "table", "figure", "provenance_block", "flags"]


def num(x: object, digits: int = 3) -> str:
    """The one way a page prints a number: `digits` significant digits ("-" for None)."""
    if x is None:
        return "-"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"not a number: {x!r}")
    if isinstance(x, int):
        return str(x)
    if not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}"


def cms(x: float | None) -> float | None:
    """Metres (per second) as centimetres (per second); None stays None."""
    return None if x is None else 100 * x


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    """A markdown table, then a blank line."""
    return [
        "| " + " | ".join(header) + " |",
        "| " + " | ".join("---" for _ in header) + " |",
        *("| " + " | ".join(r) + " |" for r in rows),
        "",
    ]


def figure(run: Run, name: str, here: Path, caption: str, alt: str | None = None) -> list[str]:
    """The run's figure `name` linked relative to the page's folder `here`, with `caption`
    (what to look at in it) as an italic line under it and `alt` (default: the caption) as
    its alt text (nothing if the run has no such file)."""
    f = run.path / name
    if not f.is_file():
        return []
    return [f"![{alt or caption}]({Path(os.path.relpath(f, here)).as_posix()})", "", f"*{caption}*", ""]


def provenance_block(provenance: dict | None, folder: Path) -> list[str]:
    """The box that says how a run was obtained (command, commit, date, machine,
    versions: `pd_mujoco.provenance`), or that its folder `folder` did not record it."""
    if not isinstance(provenance, dict):
        return [
            '!!! warning "How this was obtained: not recorded"',
            f"    `{folder.name}` was written before runs recorded their command, commit, date and machine.",
            "",
        ]
    lines = [
        '!!! info "How this was obtained"',
        f"    - command: `{provenance.get('command')}`",
        f"    - commit: `{provenance.get('commit')}`",
        f"    - date: {provenance.get('date')}",
        f"    - machine: {provenance.get('machine')}",
    ]
    versions = provenance.get("versions") or {}
    if versions:
        lines.append("    - versions: " + ", ".join(f"{k} {v}" for k, v in versions.items() if v))
    return lines + [""]


def flags(provenance: dict | None, flag: str) -> list[str]:
    """The values given to `flag` in the recorded command."""
    words = shlex.split((provenance or {}).get("command", ""))
    return [words[i + 1] for i, w in enumerate(words[:-1]) if w == flag]
