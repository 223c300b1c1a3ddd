#!/usr/bin/env python3
"""Hand fixes after move.py that its generic rules do not cover (idempotent): attribute uses
`K.<name>` of names that moved from the kernel to `engines.kernel_runs`."""
import re
from pathlib import Path

RUNS = ("run_batch", "run_blocks", "simulate_history", "set_threads")


def fix_kernel_runs(path: Path) -> bool:
    text = path.read_text()
    if not re.search(r"\bK\.(%s)\b" % "|".join(RUNS), text):
        return False
    text = re.sub(r"\bK\.(%s)\b" % "|".join(RUNS), r"KR.\1", text)
    # every `import kernel as K` also imports kernel_runs as KR (same package, same indentation)
    text = re.sub(r"^(\s*)from (\S+) import kernel as K$", r"\1from \2 import kernel as K\n\1from \2 import kernel_runs as KR",
                  text, flags=re.M)
    text = re.sub(r"^(\s*)from (\S+) import kernel as K\n\1from \2 import kernel_runs as KR\n\1from \2 import kernel_runs as KR$",
                  r"\1from \2 import kernel as K\n\1from \2 import kernel_runs as KR", text, flags=re.M)
    path.write_text(text)
    return True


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
            if fix_kernel_runs(p):
                print(f"  KR: {p}")


if __name__ == "__main__":
    main()
