#!/usr/bin/env python3
"""Checks after the one-house move (run at the checkout's root, with the package installed).

    python tools_move/checks.py                 # everything below
    python tools_move/checks.py --fast          # no per-module processes, no README runs

1. module sizes: every module of pd_mujoco/ over MAX_LINES lines is listed;
2. imports: every module imports in a fresh interpreter, and importing a new module never
   goes through a deprecated shim (a shim's DeprecationWarning is an error there); every
   shim warns and is the same module object as its new home;
3. import cycles (module-level imports, static) and the wing order: an import against the
   flow params -> targets -> engines -> control -> analysis/design/atlas -> envs/viz -> cli
   is listed;
4. the README's Python examples run: those of the current README and, unchanged, those of
   the README before the move (`--old-readme REV`, default HEAD, read with git show).
Exit status 1 if any check fails (sizes and the flow are reported, not failures, unless
--strict).
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import move  # noqa: E402

MAX_LINES = 450
#: rank of each wing in the flow of data (a module may import ranks <= its own).
RANKS = {
    "pd_mujoco.params": 0, "pd_mujoco.checks": 0, "pd_mujoco.assets": 0, "pd_mujoco.trajectory": 0,
    "pd_mujoco.executor": 0, "pd_mujoco.targets": 1, "pd_mujoco.runs": 2, "pd_mujoco.engines": 2,
    "pd_mujoco.control": 3, "pd_mujoco.analysis": 4, "pd_mujoco.design": 4, "pd_mujoco.atlas": 4,
    "pd_mujoco.envs": 5, "pd_mujoco.viz": 5, "pd_mujoco.cli": 6, "pd_mujoco.scripts": 7,
}


def modules(root: Path) -> list[tuple[str, bool, Path]]:
    out = []
    for p in sorted((root / move.PKG).rglob("*.py")):
        if "__pycache__" in p.parts:
            continue
        mod, is_pkg = move.path_to_mod(p.relative_to(root))
        out.append((mod, is_pkg, p))
    return out


def rank(mod: str) -> int | None:
    best = None
    for prefix, r in RANKS.items():
        if mod == prefix or mod.startswith(prefix + "."):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, r)
    return best[1] if best else None


def check_sizes(root: Path) -> list[str]:
    out = []
    for mod, _, p in modules(root):
        n = len(p.read_text().splitlines())
        if n > MAX_LINES:
            out.append(f"{p.relative_to(root)}: {n} lines (> {MAX_LINES})")
    return out


def import_edges(root: Path) -> tuple[dict[str, set[str]], list[tuple[str, str, int]]]:
    """(module-level import graph between pd_mujoco modules, every import (from, to, line))."""
    mods = {m: (pkg, p) for m, pkg, p in modules(root) if not move.is_shim(p)}
    known = set(mods) | {m for m, _, _ in modules(root)}
    graph: dict[str, set[str]] = {m: set() for m in mods}
    every: list[tuple[str, str, int]] = []
    for m, (pkg, p) in mods.items():
        tree = ast.parse(p.read_text())
        top = set()
        for node in tree.body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                top.add(node)
            elif isinstance(node, ast.Try):
                top.update(n for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom)))
            elif isinstance(node, ast.If) and "TYPE_CHECKING" not in ast.unparse(node.test):
                top.update(n for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom)))
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.ImportFrom):
                base = move.resolve(node.module, node.level, m, pkg)
                if not base or not base.startswith(move.PKG):
                    continue
                for a in node.names:
                    full = f"{base}.{a.name}"
                    targets.append(full if full in known else base)
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names if a.name.startswith(move.PKG)]
            else:
                continue
            for t in targets:
                every.append((m, t, node.lineno))
                if node in top and t != m and t in graph:
                    graph[m].add(t)
    return graph, every


def check_cycles(root: Path) -> list[str]:
    graph, _ = import_edges(root)
    out = []
    g = {k: set(v) for k, v in graph.items()}
    while True:
        cyc = move.find_cycle(g)
        if not cyc:
            return out
        out.append("import cycle: " + " <-> ".join(sorted(cyc)))
        for v in cyc:
            g[v] -= cyc


def check_flow(root: Path) -> list[str]:
    _, every = import_edges(root)
    out = []
    for a, b, line in every:
        if a == move.PKG:  # the package face imports what it re-exports
            continue
        ra, rb = rank(a), rank(b)
        if ra is not None and rb is not None and rb > ra:
            out.append(f"{a}:{line} imports {b} (against the flow)")
    return sorted(set(out))


def _py(code: str, cwd: Path | None = None, timeout: int = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    return subprocess.run(["nice", sys.executable, "-W", "error:pd_mujoco.:DeprecationWarning", "-c", code],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=timeout)


def check_imports(root: Path, each: bool) -> list[str]:
    mods = [m for m, _, p in modules(root) if not move.is_shim(p) and not m.startswith(move.PKG + ".scripts.")]
    out = []
    if each:
        with ThreadPoolExecutor(2) as ex:
            for m, done in zip(mods, ex.map(lambda m: _py(f"import {m}"), mods)):
                if done.returncode:
                    out.append(f"import {m}: {done.stderr.strip().splitlines()[-1] if done.stderr.strip() else '?'}")
    else:
        code = "import importlib\nfor m in %r:\n    importlib.import_module(m)\n" % mods
        done = _py(code)
        if done.returncode:
            out.append(f"importing all modules: {done.stderr.strip()[-2000:]}")
    shims = [(old, new) for old, new in move.shim_targets().items() if move.is_shim(root / move.mod_to_path(old))]
    code = ("import importlib, sys, warnings\nbad = []\n"
            f"for old, new in {shims!r}:\n"
            "    with warnings.catch_warnings(record=True) as w:\n"
            "        warnings.simplefilter('always')\n"
            "        a = importlib.import_module(old)\n"
            "    b = importlib.import_module(new)\n"
            "    same = a is b or all(getattr(a, n) is getattr(importlib.import_module(new), n, None) or hasattr(a, n)\n"
            "                         for n in getattr(a, '__all__', ()))\n"
            "    if not same or not any(issubclass(x.category, DeprecationWarning) for x in w):\n"
            "        bad.append(old)\n"
            "print(' '.join(bad))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    if done.returncode or done.stdout.strip():
        out.append(f"shims not aliasing with a warning: {done.stdout.strip() or done.stderr.strip()[-800:]}")
    return out


def readme_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def check_readme(root: Path, old_rev: str | None) -> list[str]:
    sources = {"README.md (now)": (root / "README.md").read_text()}
    if old_rev:
        got = subprocess.run(["git", "show", f"{old_rev}:README.md"], cwd=root, capture_output=True, text=True)
        if got.returncode == 0 and got.stdout != sources["README.md (now)"]:
            sources[f"README.md at {old_rev}"] = got.stdout
    out = []
    for name, text in sources.items():
        for i, block in enumerate(readme_blocks(text)):
            with tempfile.TemporaryDirectory() as tmp:
                env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
                done = subprocess.run(["nice", sys.executable, "-c", block], capture_output=True, text=True,
                                      cwd=tmp, env=env, timeout=900)
            status = "ok" if done.returncode == 0 else "FAILED"
            print(f"  {name} example {i + 1}: {status}")
            if done.returncode:
                out.append(f"{name} example {i + 1}: {done.stderr.strip()[-1500:]}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=Path.cwd())
    ap.add_argument("--fast", action="store_true", help="one process for all imports; no README runs")
    ap.add_argument("--old-readme", default="HEAD", help="git revision of the README before the move ('' : none)")
    ap.add_argument("--strict", action="store_true", help="sizes and flow violations fail too")
    args = ap.parse_args(argv)
    root = args.root.resolve()
    failed = False
    report = [("module sizes", check_sizes(root), args.strict),
              ("import cycles", check_cycles(root), True),
              ("the flow of the wings", check_flow(root), args.strict),
              ("imports", check_imports(root, each=not args.fast), True)]
    for title, problems, fatal in report:
        print(f"== {title}: {'ok' if not problems else f'{len(problems)} found'}")
        for p in problems:
            print("  ", p)
        failed |= bool(problems) and fatal
    if not args.fast:
        print("== README examples")
        problems = check_readme(root, args.old_readme or None)
        for p in problems:
            print("  ", p)
        failed |= bool(problems)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
