#!/usr/bin/env python3
"""ruff (lint + format) and mypy for the one house, applied AFTER move.py and unify.py.

    python tools_move/lint.py            # config + ruff --fix + ruff format + mypy baseline
    python tools_move/lint.py --check    # only report (ruff check, ruff format --check, mypy)

Steps (idempotent):
1. pyproject.toml gains [tool.ruff] (line length 120, py311; lint rules E, F, W, I (isort),
   UP; ignored: E741 (l, I are physics names here), E731 (one-line lambdas)), [tool.mypy]
   (lenient: missing third-party stubs ignored, bodies of unannotated functions unchecked,
   mypy's defaults otherwise) and ruff + mypy in the `test` extra;
   .pre-commit-config.yaml runs the same three checks (local hooks: the versions of the
   environment, no download); the Makefile's `test` runs them before pytest, `make lint`
   alone.
2. `ruff check --fix` then `ruff format` over pd_mujoco/ scripts/ tests/ benchmarks/; what
   ruff cannot fix is printed (fix it by hand; a handful of long docstring lines today).
3. mypy over pd_mujoco/; the modules that have errors today are written to a
   [[tool.mypy.overrides]] `ignore_errors` list (the burn-down list, printed), so mypy is
   clean on every other module and a new error anywhere else fails `make test`.
Needs ruff and mypy in the environment (`pip install -e '.[test]'` after step 1).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

RUFF, MYPY = "ruff>=0.17,<0.18", "mypy>=2.4,<3"
PATHS = ["pd_mujoco", "scripts", "tests", "benchmarks"]

RUFF_CONFIG = """
[tool.ruff]
line-length = 120
target-version = "py311"
extend-exclude = ["tools_move"]

[tool.ruff.lint]
select = ["E", "F", "W", "I", "UP"]
# E741: l (pendulum length), I are the paper's names; E731: one-line lambdas as inputs
ignore = ["E741", "E731"]

[tool.ruff.lint.isort]
known-first-party = ["pd_mujoco"]

[tool.mypy]
python_version = "3.11"
files = ["pd_mujoco"]
exclude = ["^pd_mujoco/scripts/"]
# Lenient: third-party packages without stubs (mujoco, numba, dm_control, dask, ...) are Any;
# the bodies of functions without annotations are not checked (mypy's default).
ignore_missing_imports = true
warn_unused_configs = true
"""

PRE_COMMIT = """# pre-commit install   (then every commit runs what `make lint` runs)
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
"""

MAKE_LINT = """lint: install
\t$(VENV)/bin/ruff check .
\t$(VENV)/bin/ruff format --check .
\t$(VENV)/bin/mypy
"""


def tool(name: str) -> str:
    venv = Path(".venv/bin") / name
    return str(venv) if venv.exists() else (shutil.which(name) or name)


def configure(root: Path) -> None:
    py = root / "pyproject.toml"
    text = py.read_text()
    if "[tool.ruff]" not in text:
        text = text.rstrip("\n") + "\n" + RUFF_CONFIG
    m = re.search(r'^test = \[(.*)\]$', text, re.M)
    if m and "ruff" not in m.group(1):
        text = text[: m.end(1)] + f', "{RUFF}", "{MYPY}"' + text[m.end(1):]
    py.write_text(text)
    pc = root / ".pre-commit-config.yaml"
    if not pc.exists():
        pc.write_text(PRE_COMMIT)
    mk = root / "Makefile"
    text = mk.read_text()
    if "\nlint:" not in text:
        text = text.replace(".PHONY: install run test bench clean", ".PHONY: install run test lint bench clean")
        text = re.sub(r"^test: install\n", "test: lint\n", text, flags=re.M)
        text = text.replace("\nbench:", "\n" + MAKE_LINT + "\nbench:", 1)
        mk.write_text(text)
    print("config: pyproject.toml [tool.ruff] [tool.mypy], .pre-commit-config.yaml, Makefile lint")


def ruff(root: Path, check_only: bool) -> int:
    r = tool("ruff")
    if not check_only:
        subprocess.run([r, "check", "--fix", "--silent", *PATHS], cwd=root)
        subprocess.run([r, "format", "-q", *PATHS], cwd=root)
    a = subprocess.run([r, "check", "--output-format", "concise", *PATHS], cwd=root, capture_output=True, text=True)
    b = subprocess.run([r, "format", "--check", *PATHS], cwd=root, capture_output=True, text=True)
    print("ruff check:", "clean" if a.returncode == 0 else "\n" + a.stdout.strip())
    print("ruff format --check:", "clean" if b.returncode == 0 else "\n" + b.stdout.strip())
    return a.returncode or b.returncode


def mypy(root: Path, check_only: bool) -> int:
    done = subprocess.run(["nice", tool("mypy")], cwd=root, capture_output=True, text=True)
    bad = sorted({line.split(":")[0] for line in done.stdout.splitlines() if ": error:" in line})
    if check_only or not bad:
        print("mypy:", "clean" if done.returncode == 0 else "\n" + done.stdout.strip()[-4000:])
        return done.returncode
    mods = [p[:-3].replace("/", ".").removesuffix(".__init__") for p in bad]
    py = root / "pyproject.toml"
    text = py.read_text()
    block = ("\n# The burn-down list: modules with mypy errors when the checker came in. Remove a line\n"
             "# once its module is clean; any error elsewhere fails `make lint`.\n"
             "[[tool.mypy.overrides]]\nmodule = [\n" + "".join(f'  "{m}",\n' for m in mods) +
             "]\nignore_errors = true\n")
    text = re.sub(r"\n# The burn-down list:.*?ignore_errors = true\n", "", text, flags=re.S)
    py.write_text(text.rstrip("\n") + "\n" + block)
    print(f"mypy: {len(mods)} modules with errors put on the burn-down list: {', '.join(mods)}")
    done = subprocess.run(["nice", tool("mypy")], cwd=root, capture_output=True, text=True)
    print("mypy now:", "clean" if done.returncode == 0 else done.stdout.strip()[-2000:])
    return done.returncode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=Path.cwd())
    ap.add_argument("--check", action="store_true", help="report only, change nothing")
    args = ap.parse_args(argv)
    root = args.root.resolve()
    if not args.check:
        configure(root)
    rc = ruff(root, args.check)
    rc |= mypy(root, args.check)
    return 1 if rc else 0


if __name__ == "__main__":
    sys.exit(main())
