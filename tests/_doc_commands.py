"""The command lines of the README and the docs pages, and how the tests run them as typed.

The rule (what counts as a command line of a page):

- every line of a fenced ```` ```bash ```` block (a line ending in `\\` joins the next; a
  line that is only a comment is none), and in a ```` ```console ```` block every line after
  a `$ ` prompt;
- every inline code span of the prose that starts with `python scripts/`, `pd-NAME ` (with
  arguments: a bare `pd-run-cycle` is a name) or `make ` and holds no `...` (a span with
  `...` is a pattern, such as `python scripts/...`, not a command).

A command succeeds when it exits 0, or with the status its comment states (`# exit 1: ...`,
for a check whose documented answer is "no"). A command a page repeats (the same line
again, in prose) runs once. Indented code blocks are not read: a command belongs in a
```` ```bash ```` block (`test_every_command_is_in_a_bash_block_and_every_stand_in_is_used` holds the pages to it).

Each command runs as typed, through `bash`, in a sandbox folder that looks like a fresh
clone with the venv active: the repository's top-level files linked in (scripts, gaits,
profiles, models, pyproject.toml, ...), `docs/` copied (a command may write into it),
`.venv/bin` first on `PATH`, `MUJOCO_GL=egl`, no `runs/` yet. The commands of one page run
in order in one sandbox, so a later line may use what an earlier one wrote. Each has a
time cap (`CAP_S`).

What does not run as typed is listed in `INSTEAD`, each with its reason and the command
that runs in its place (its `--help`, or `make -n`): nothing is skipped silently.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: Seconds one command may take.
CAP_S = 420

_SPAN = re.compile(r"(?<!`)`((?:python scripts/|pd-[a-z-]+ |make )[^`]*)`(?!`)")
_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
_STARTS = ("python ", "pd-", "make ", "pip ", ".venv/", "mkdocs ", "dask ", "DASK_")

#: (regular expression on the command, reason, what runs instead: "help" runs the command's
#: script or program with its sub-command (if any) and `--help`; "make-n" is `make -n TARGET`).
INSTEAD: list[tuple[str, str, str]] = [
    (
        r"^make (run|test|test-fast|lint|docs|results|bench|install|browser|clean)\b",
        "a make target builds .venv or runs the suite or a study: the suite itself runs them",
        "make-n",
    ),
    (r"^pip (wheel|install)\b", "tests/test_packaging.py builds and installs the wheel in a fresh venv", "help"),
    (r"^python -m mujoco\.viewer\b", "the viewer opens a window: needs a display", "help"),
    (
        r"--torque-limit 0\.1 0\.2 0\.3 0\.45 0\.6",
        "the five-bound gait study: 3-5 min per bound on the 2-core machine (docs/runs/gait_study*)",
        "help",
    ),
    (
        r"^python scripts/optimize_gait\.py (--objective from-rest|--robust)\b",
        "a gait study over the robustness set or from rest: several minutes on 2 cores",
        "help",
    ),
    (
        r"atlas4d\.zarr",
        "the 4-D atlas of docs/runs/atlas (41 min on 2 workers at a load of 15-19) and its plots",
        "help",
    ),
    (
        r"^python scripts/crossval\.py --out runs/crossval --periods 10$",
        "tests/analysis/test_crossval.py runs this very command and asserts its bounds",
        "help",
    ),
    (r"\bHOST\b", "needs a running Dask cluster at HOST (a server runs until stopped)", "help"),
    (r"--batch 20\b", "twenty seeded floors and payloads: minutes", "help"),
    (
        r"^python scripts/codesign\.py\b",
        "the joint co-design: a map of gait searches, 7.5 min or more on two idle cores (docs/codesign.md)",
        "help",
    ),
]


def commands(text: str) -> list[str]:
    """The command lines of one page's markdown text, in order (see the module's docstring)."""
    found: list[tuple[int, str]] = []
    fenced = []
    for m in _FENCE.finditer(text):
        fenced.append((m.start(), m.end()))
        lang, body = m.group(1), m.group(2)
        if lang not in ("bash", "console"):
            continue
        joined = re.sub(r"\\\n\s*", "", body)
        for line in joined.splitlines():
            line = line.strip()
            if lang == "console":
                if not line.startswith("$ "):
                    continue
                line = line[2:]
            if line and not line.startswith("#"):
                found.append((m.start(), line))
    for m in _SPAN.finditer(text):
        if "..." not in m.group(1) and not any(a <= m.start() < b for a, b in fenced):
            found.append((m.start(), m.group(1)))
    once: dict[str, str] = {}  # a command the page repeats (its comment aside) runs once
    for _, line in sorted(found, key=lambda p: p[0]):
        once.setdefault(re.sub(r"\s+#[^'\"]*$", "", line), line)
    return list(once.values())


def indented_commands(text: str) -> list[str]:
    """Lines of indented code blocks (outside fences) that look like commands."""
    outside = _FENCE.sub("", text)
    lines = outside.splitlines()
    hits = []
    for i, line in enumerate(lines):
        body = line[4:]
        if line.startswith("    ") and body.lstrip() == body and body.startswith(_STARTS):
            if i == 0 or not lines[i - 1].strip() or lines[i - 1].startswith("    "):
                hits.append(body)
    return hits


def replacement(command: str) -> tuple[str, str] | None:
    """(the command that runs instead, the reason), or None when the command runs as typed."""
    for pattern, reason, how in INSTEAD:
        if re.search(pattern, command):
            words = [w for w in command.split(" #")[0].split() if not re.match(r"^[A-Z_]+=", w)]
            if how == "make-n":
                return f"make -n {words[1]}", reason
            program = words[:2] if words[0] in ("python", "dask", "pip") else words[:1]
            if words[0] == "python" and words[1] == "-m":
                program = words[:3]
            sub = [
                w for w in words[len(program) : len(program) + 1] if w in ("run", "plot", "info", "check", "library")
            ]
            return " ".join([*program, *sub, "--help"]), reason
    return None


def sandbox(folder: Path) -> Path:
    """A folder that looks like a fresh clone (see the module's docstring); returns it."""
    skip = {".git", ".venv", "docs", "runs", "site", "build", "dist", "__pycache__", ".mypy_cache", ".ruff_cache"}
    for entry in ROOT.iterdir():
        if entry.name not in skip and not entry.name.endswith(".egg-info"):
            (folder / entry.name).symlink_to(entry)
    (folder / ".venv").symlink_to(ROOT / ".venv")
    shutil.copytree(ROOT / "docs", folder / "docs", ignore=shutil.ignore_patterns("__pycache__"))
    return folder


def environment() -> dict[str, str]:
    """The venv active, headless rendering, no progress bars."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "COLUMNS")}
    env["PATH"] = f"{ROOT / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(ROOT / ".venv")
    env["MUJOCO_GL"] = "egl"
    return env


def run_page(name: str, text: str, folder: Path) -> list[str]:
    """Run every command of one page in a sandbox; returns the failures, one line each
    (the command, its exit status, the last line of its stderr), and prints each timing."""
    box = sandbox(folder)
    env = environment()
    failures = []
    for command in commands(text):
        instead = replacement(command)
        typed = instead[0] if instead else command
        start = time.monotonic()
        try:
            done = subprocess.run(
                ["bash", "-o", "pipefail", "-c", typed],
                cwd=box,
                env=env,
                capture_output=True,
                text=True,
                timeout=CAP_S,
                stdin=subprocess.DEVNULL,
            )
        except subprocess.TimeoutExpired:
            failures.append(f"{name}: `{command}` took over {CAP_S} s")
            continue
        took = time.monotonic() - start
        print(f"{took:7.1f} s  {name}: {typed}" + (f"   (instead of `{command}`: {instead[1]})" if instead else ""))
        stated = re.search(r"#\s*exit (\d+)\b", command)
        if done.returncode != (int(stated.group(1)) if stated else 0):
            last = (done.stderr.strip().splitlines() or [""])[-1]
            failures.append(f"{name}: `{typed}` exited {done.returncode}: {last}")
    return failures
