#!/usr/bin/env python3
"""Hand fixes after move.py that its generic rules do not cover (idempotent): attribute uses
`alias.NAME` of names that moved from a split module's main part to a sibling part; the cli
face's import of the base `folders` module; self-imports left by a definition move."""
import ast
import re
from pathlib import Path

#: module split with a main part: (package, main part) -> sibling parts whose names moved out of it.
SIBLINGS = {("engines", "kernel"): ("kernel_runs",),
            ("design", "gait_eval"): ("cycles", "series_cycles")}


def _defined(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for n in tree.body:
        if isinstance(n, (ast.FunctionDef, ast.ClassDef)):
            out.add(n.name)
        elif isinstance(n, ast.Assign):
            for t in n.targets:
                for x in ast.walk(t):
                    if isinstance(x, ast.Name):
                        out.add(x.id)
    return out


def fix_sibling_attributes(path: Path) -> bool:
    """`alias.NAME` where alias is `from <..>pkg import main [as alias]` and NAME now lives in a
    sibling part: rewritten to the sibling's module, imported beside the main one."""
    text = path.read_text()
    changed = False
    for (pkg, main), sibs in SIBLINGS.items():
        m = re.search(r"^(\s*)from (\S*%s) import %s(?: as (\w+))?$" % (re.escape(pkg), main), text, flags=re.M)
        if not m:
            continue
        indent, base, alias = m.group(1), m.group(2), m.group(3) or main
        main_names = _defined(Path("pd_mujoco", pkg, main + ".py"))
        for sib in sibs:
            names = _defined(Path("pd_mujoco", pkg, sib + ".py")) - main_names
            sib_alias = "KR" if sib == "kernel_runs" else sib
            pat = r"\b%s\.(%s)\b" % (re.escape(alias), "|".join(sorted(names, key=len, reverse=True)))
            if not re.search(pat, text):
                continue
            text = re.sub(pat, sib_alias + r".\1", text)
            line = f"{indent}from {base} import {sib}" + (f" as {sib_alias}" if sib_alias != sib else "")
            if line not in text:
                text = text[:m.end()] + "\n" + line + text[m.end():]
            changed = True
    if changed:
        path.write_text(text)
    return changed


def drop_self_imports(path: Path) -> bool:
    """A function-level `from .<itself> import X` left where X moved into the module itself."""
    text = path.read_text()
    new = re.sub(r"^\s*from \.%s import \w+\n" % path.stem, "", text, flags=re.M)
    if new != text:
        path.write_text(new)
    return new != text


def fix_face_imports() -> None:
    """The cli package's face re-exports the result folders, a base module outside the package."""
    p = Path("pd_mujoco/cli/__init__.py")
    text = p.read_text()
    if "from .folders import" in text:
        p.write_text(text.replace("from .folders import", "from ..folders import"))
        print(f"  face: {p}")


def main() -> None:
    fix_face_imports()
    for p in sorted(Path("pd_mujoco").rglob("*.py")):
        if drop_self_imports(p):
            print(f"  self-import: {p}")
    for root in ("pd_mujoco", "tests", "benchmarks", "scripts"):
        for p in sorted(Path(root).rglob("*.py")):
            if fix_sibling_attributes(p):
                print(f"  siblings: {p}")


if __name__ == "__main__":
    main()
