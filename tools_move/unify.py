#!/usr/bin/env python3
"""Local, low-risk unifications of issue 21, applied AFTER tools_move/move.py (idempotent).

    python tools_move/unify.py [--only dead,mpl,rename,threads]

dead     removes the dead definitions of DEAD (a top-level function or constant) when no file
         of pd_mujoco/, scripts/, tests/, benchmarks/ names it outside its own definition and
         __all__ entry; a definition still in use is kept and printed.
mpl      `matplotlib.use("Agg")` only in CLI entries: the calls leave every module outside
         pd_mujoco/cli/ (library code, analysis/plots.py at import included) and each command
         module of pd_mujoco/cli/ sets it once at import; tests/conftest.py sets MPLBACKEND=Agg.
rename   names that say something else than what they hold (RENAMES), renamed as whole
         words in pd_mujoco/, scripts/, tests/, benchmarks/: kernel.PAR_TORQUE (it holds the
         forcing code) -> PAR_FORCING.
threads  numba threads are scoped: engines/kernel.py gains `threads(n)`, a context manager
         that restores the previous count, and each `K.set_threads(x)` statement inside a
         function becomes `with K.threads(x):` around the rest of its block. Left alone:
         atlas.compute.warm_kernel (a Dask worker's own process-wide setting, by design).
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

#: (module file, name): the dead code the issue lists.
DEAD = [("pd_mujoco/analysis/crossval.py", "run_crossval"), ("pd_mujoco/engines/mujoco/model.py", "MUJOCO_SOLIMP")]
KEEP_GLOBAL_THREADS = {"warm_kernel"}
RENAMES = {"PAR_TORQUE": "PAR_FORCING"}
KERNEL = Path("pd_mujoco/engines/kernel_runs.py")

THREADS_CM = '''

@contextlib.contextmanager
def threads(n: int | None):
    """Within the block, `run_batch` uses n numba threads (None: all cores); the count in
    force before is restored after it, whatever happens inside."""
    before = numba.get_num_threads()
    set_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(before)
'''


def sources(root: Path) -> list[Path]:
    out = []
    for top in ("pd_mujoco", "scripts", "tests", "benchmarks"):
        out += [p for p in (root / top).rglob("*.py") if "__pycache__" not in p.parts]
    return out


def drop_from_all(text: str, name: str) -> str:
    q = re.escape(f'"{name}"')
    new = re.sub(q + r",[ \t]*\n?[ \t]*", "", text, count=1)
    return new if new != text else re.sub(r",\s*" + q, "", text, count=1)


def dead(root: Path) -> None:
    for rel, name in DEAD:
        path = root / rel
        if not path.exists():
            print(f"dead: {rel} missing; skipped {name}")
            continue
        text = path.read_text()
        tree = ast.parse(text)
        node = next((n for n in tree.body if getattr(n, "name", None) == name
                     or (isinstance(n, ast.Assign) and any(getattr(t, "id", None) == name for t in n.targets))), None)
        if node is None:
            print(f"dead: {name} already gone from {rel}")
            continue
        pattern = re.compile(r"\b" + re.escape(name) + r"\b")
        users = []
        for p in sources(root):
            t = p.read_text()
            if p == path:
                t = "\n".join(t.splitlines()[: node.lineno - 1] + t.splitlines()[node.end_lineno:])
                t = t.replace(f'"{name}"', "")
            if pattern.search(t):
                users.append(str(p.relative_to(root)))
        if users:
            print(f"dead: {name} kept, named in {users}")
            continue
        lines = text.splitlines(keepends=True)
        start = node.lineno - 1
        while start > 0 and lines[start - 1].lstrip().startswith("#"):
            start -= 1
        text = "".join(lines[:start] + lines[node.end_lineno:])
        text = drop_from_all(text, name)
        path.write_text(re.sub(r"\n{4,}", "\n\n\n", text))
        print(f"dead: removed {name} from {rel}")


def mpl(root: Path) -> None:
    call = re.compile(r"^[ \t]*matplotlib\.use\([\"']Agg[\"']\)[ \t]*(#.*)?\n", re.M)
    for p in sources(root):
        rel = p.relative_to(root)
        if rel.parts[:2] == ("pd_mujoco", "cli") or rel.parts[0] != "pd_mujoco":
            continue
        text = p.read_text()
        new = call.sub("", text)
        if new != text:
            # `import matplotlib` left unused is removed by `ruff check --fix` (lint.py)
            p.write_text(new)
            print(f"mpl: removed matplotlib.use from {rel}")
    for p in sorted((root / "pd_mujoco" / "cli").glob("*.py")):
        if p.stem in ("__init__", "parsing", "exits", "folders"):
            continue
        text = p.read_text()
        if re.search(r"^matplotlib\.use\(", text, re.M):
            continue
        tree = ast.parse(text)
        end = max(n.end_lineno for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom)))
        lines = text.splitlines(keepends=True)
        add = ["import matplotlib\n"] if not re.search(r"^import matplotlib$", text, re.M) else []
        add.append('matplotlib.use("Agg")  # a command writes files and never opens a window\n')
        # a call inside main() of the command is now redundant
        body = call.sub("", "".join(lines[end:]))
        p.write_text("".join(lines[:end]) + "".join(add) + body)
        print(f"mpl: {p.relative_to(root)} sets the Agg backend at import")
    conf = root / "tests" / "conftest.py"
    if conf.exists() and "MPLBACKEND" not in conf.read_text():
        text = conf.read_text()
        tree = ast.parse(text)
        first = tree.body[1] if ast.get_docstring(tree) else tree.body[0]
        lines = text.splitlines(keepends=True)
        at = first.lineno - 1
        fut = [n for n in tree.body if isinstance(n, ast.ImportFrom) and n.module == "__future__"]
        if fut:
            at = fut[-1].end_lineno
        lines.insert(at, '\nimport os\n\nos.environ.setdefault("MPLBACKEND", "Agg")  # the library sets no backend\n')
        conf.write_text("".join(lines))
        print("mpl: tests/conftest.py sets MPLBACKEND=Agg")


def threads(root: Path) -> None:
    kernel = root / KERNEL
    text = kernel.read_text()
    if "def threads(" not in text:
        tree = ast.parse(text)
        fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "set_threads")
        lines = text.splitlines(keepends=True)
        text = "".join(lines[: fn.end_lineno]) + THREADS_CM + "".join(lines[fn.end_lineno:])
        if not re.search(r"^import contextlib$", text, re.M):
            text = re.sub(r"^import math$", "import contextlib\nimport math", text, count=1, flags=re.M)
        text = re.sub(r'"set_threads",', '"set_threads", "threads",', text, count=1)
        kernel.write_text(text)
        print("threads: engines/kernel.py gains threads(n)")
    for p in sources(root):
        if p == kernel:
            continue
        text = p.read_text()
        if "set_threads(" not in text:
            continue
        changed = True
        while changed:
            changed = False
            tree = ast.parse(text)
            for fn in ast.walk(tree):
                if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) or fn.name in KEEP_GLOBAL_THREADS:
                    continue
                for body in _bodies(fn):
                    for i, st in enumerate(body):
                        if (isinstance(st, ast.Expr) and isinstance(st.value, ast.Call)
                                and isinstance(st.value.func, ast.Attribute) and st.value.func.attr == "set_threads"):
                            text = _wrap_rest(text, st, body[i + 1:])
                            changed = True
                            break
                    if changed:
                        break
                if changed:
                    break
        if text != p.read_text():
            p.write_text(text)
            print(f"threads: {p.relative_to(root)} scopes its numba threads")


def _bodies(fn: ast.AST):
    for node in ast.walk(fn):
        for attr in ("body", "orelse", "finalbody"):
            b = getattr(node, attr, None)
            if isinstance(b, list) and b and isinstance(b[0], ast.stmt):
                yield b


def _wrap_rest(text: str, st: ast.Expr, rest: list[ast.stmt]) -> str:
    lines = text.splitlines(keepends=True)
    call = ast.get_source_segment(text, st.value)
    indent = " " * st.col_offset
    head = f"{indent}with {call.replace('set_threads(', 'threads(', 1)}:\n"
    if not rest:
        return "".join(lines[: st.lineno - 1] + [head, indent + "    pass\n"] + lines[st.end_lineno:])
    end = rest[-1].end_lineno
    inner = ["    " + ln if ln.strip() else ln for ln in lines[st.end_lineno:end]]
    return "".join(lines[: st.lineno - 1] + [head] + inner + lines[end:])


def rename(root: Path) -> None:
    for old, new in RENAMES.items():
        pat = re.compile(r"\b" + re.escape(old) + r"\b")
        for p in sources(root):
            text = p.read_text()
            if pat.search(text):
                p.write_text(pat.sub(new, text))
                print(f"rename: {old} -> {new} in {p.relative_to(root)}")


STEPS = {"dead": dead, "mpl": mpl, "rename": rename, "threads": threads}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=Path.cwd())
    ap.add_argument("--only", default=",".join(STEPS))
    args = ap.parse_args(argv)
    root = args.root.resolve()
    if not (root / KERNEL).exists():
        print("error: run tools_move/move.py first (no pd_mujoco/engines/kernel.py)", file=sys.stderr)
        return 2
    for name in args.only.split(","):
        STEPS[name](root)
    return 0


if __name__ == "__main__":
    sys.exit(main())
