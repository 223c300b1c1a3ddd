"""Every snippet and command in README.md runs as written.

- Python blocks are executed as they stand (a fresh interpreter each, in an empty folder).
- Every command line (the commands table, the ```bash blocks; the rule is in
  tests/_doc_commands.py) runs as typed, on the small arguments the README gives it.
- `make run` / `make test` / `make docs`: the targets exist (`make -n`); running them is
  the suite itself. `pip wheel` / `pip install` of the wheel: tests/test_packaging.py.
- The README stays a front door: at most 150 lines, and its links point at files.
"""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from _doc_commands import run_page

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
PYTHON_BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)
TABLE_COMMANDS = re.findall(r"^\| `(python scripts/[^`]+)` \|", README, flags=re.M)


def _env():
    import os

    return {**os.environ, "MUJOCO_GL": "egl"}


def test_readme_is_short_and_its_links_resolve():
    assert len(README.splitlines()) <= 150
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), f"README links to {target!r}, which does not exist"


@pytest.mark.slow
@pytest.mark.parametrize("i", range(len(PYTHON_BLOCKS)))
def test_python_snippet_runs_as_written(i, tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", PYTHON_BLOCKS[i]], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env()
    )
    assert done.returncode == 0, done.stderr[-2000:]


def test_the_table_lists_every_command():
    scripts = sorted(p.name for p in (ROOT / "scripts").glob("*.py") if p.name != "__init__.py")
    assert sorted(shlex.split(c)[1].removeprefix("scripts/") for c in TABLE_COMMANDS) == scripts


@pytest.mark.slow
def test_every_command_line_runs_as_typed(tmp_path):
    """Each command line of the README (the rule: tests/_doc_commands.py), run as typed in a
    sandbox that looks like a fresh clone with the venv active, in order, each under a time
    cap; the few that cannot run here (a make target, pip) run their stated stand-in."""
    failures = run_page("README.md", README, tmp_path)
    assert not failures, "\n".join(failures)


def test_make_targets_exist():
    for target in re.findall(r"`?make (\w+)`?", README):
        done = subprocess.run(["make", "-n", target], cwd=ROOT, capture_output=True, text=True, timeout=30)
        assert done.returncode == 0, f"make {target}: {done.stderr}"


def _modules(folder: Path) -> set[str]:
    """The public modules of one package folder (no __init__, no _private)."""
    return {p.stem for p in folder.glob("*.py") if not p.stem.startswith("_")}


def test_the_layout_block_matches_the_tree():
    block = re.search(r"## Layout\n.*?```text\n(.*?)```", README, flags=re.S).group(1).splitlines()
    listed = {}
    for line in block[:-1]:  # the last line names the top-level folders
        parts = re.split(r"\s{2,}", line.strip())
        if parts[0].endswith(".py"):
            listed.setdefault("pd_mujoco/", set()).add(parts[0][:-3])
        else:
            listed[parts[0]] = set(parts[1].split())
    pkg = ROOT / "pd_mujoco"
    wings = {"pd_mujoco/": pkg} | {
        f"{p.relative_to(pkg)}/": p for p in pkg.rglob("*") if p.is_dir() and (p / "__init__.py").exists()
    }
    assert set(listed) == set(wings), "README layout: wings differ from the tree"
    for name, folder in wings.items():
        assert listed[name] == _modules(folder), (
            f"README layout: {name} lists {sorted(listed[name])}, the tree has {sorted(_modules(folder))}"
        )
    for top in block[-1].split():
        assert (ROOT / top).is_dir(), top


def test_the_sites_layout_is_the_readmes():
    """docs/index.md shows the README's layout block itself (a pymdownx snippet of the
    README's `layout` section, which `mkdocs build --strict` fails on if it is missing), so
    the two cannot drift apart, and it keeps no layout of its own."""
    index = (ROOT / "docs" / "index.md").read_text()
    assert index.count('--8<-- "README.md:layout"') == 1
    assert "```text" not in index.split("## Layout", 1)[1]
    assert README.count("--8<-- [start:layout]") == README.count("--8<-- [end:layout]") == 1
    start, end = README.index("[start:layout]"), README.index("[end:layout]")
    assert start < README.index("```text", start) < end
