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


def main() -> None:
    for root in ("pd_mujoco", "tests", "benchmarks", "scripts"):
        for p in sorted(Path(root).rglob("*.py")):
            if fix_kernel_runs(p):
                print(f"  KR: {p}")


if __name__ == "__main__":
    main()
