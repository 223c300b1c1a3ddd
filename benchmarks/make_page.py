"""Write docs/benchmarks.md from the saved benchmark output (benchmarks/results/*.json, which
each `benchmarks/bench_*.py` writes unless given --no-save): per benchmark the machine, the
commit, the time and the load before it ran, then each figure with its target and the load
averages measured with it (or, for a benchmark that prints text, its lines and the load
after). `make bench` runs every benchmark and then this; it also prints every figure that
has a target, side by side, with its load.

    .venv/bin/python benchmarks/make_page.py [--results benchmarks/results] [--out docs/benchmarks.md]
"""

import argparse
import ast
import json
from pathlib import Path

from _common import RESULTS

ROOT = Path(__file__).resolve().parent.parent

INTRO = """# Benchmarks

`make bench` runs every script in `benchmarks/` and then writes this page from what they
saved (`benchmarks/results/*.json`, via `benchmarks/make_page.py`): nothing here is typed by
hand. Speed is measured only there, as ratios against a baseline run side by side in
alternating rounds (A B A B: the shared machine's speed drifts by tens of percent within
minutes), never in timed tests. Each figure carries the 1, 5 and 15 minute load averages
measured with it; on a 2-core machine a load above 2 means other jobs took some of the
cores, and a ratio measured under it says less. Rerun `make bench` on yours.
"""


def _value(v: float) -> str:
    if v == 0 or 1e-3 <= abs(v) < 1e5:
        return f"{v:.4g}"
    return f"{v:.2e}"


def section(result: dict) -> list[str]:
    """The page's lines for one saved result."""
    c = result["conditions"]
    out = [
        f"## `{result['bench']}.py`",
        "",
        f"{c['machine']}; commit `{c['commit']}`; {c['time']}; load before {', '.join(map(str, c['load_before']))}.",
        "",
    ]
    if "figures" in result:
        out += ["| figure | value | target | load (1, 5, 15 min) | note |", "| --- | --- | --- | --- | --- |"]
        for f in result["figures"]:
            target = ""
            if f.get("target") is not None:
                target = f"{f['goal']} {_value(f['target'])}: {'met' if f['met'] else '**not met**'}"
            value = f"{_value(f['value'])} {f['unit']}".strip()
            load = ", ".join(map(str, f["load"]))
            out.append(f"| {f['name']} | {value} | {target} | {load} | {f.get('note', '')} |")
    else:
        out += ["```text", *result["lines"], "```", "", f"Load after: {', '.join(map(str, result['load_after']))}."]
    return out + [""]


def page(results: Path) -> str:
    """The whole page from the results in `results` (benchmarks in name order)."""
    lines = INTRO.splitlines() + [""]
    found = sorted(results.glob("bench_*.json"))
    for path in found:
        lines += section(json.loads(path.read_text()))
    saved = {p.stem for p in found}
    missing = sorted(p for p in Path(__file__).resolve().parent.glob("bench_*.py") if p.stem not in saved)
    if missing:
        lines += ["## Not yet run with saved output", ""]
        for p in missing:
            what = ast.get_docstring(ast.parse(p.read_text())) or ""
            lines.append(f"- `{p.name}`: {what.split(chr(10) + chr(10))[0].replace(chr(10), ' ')}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", type=Path, default=RESULTS)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md")
    args = ap.parse_args()
    args.out.write_text(page(args.results))
    print(f"wrote {args.out}; the targets:")
    for path in sorted(args.results.glob("bench_*.json")):
        for f in json.loads(path.read_text()).get("figures", []):
            if f.get("target") is not None:
                verdict = "met" if f["met"] else "NOT met"
                print(
                    f"  {f['name']:62s} {_value(f['value']):>10s} {f['unit']:14s} {f['goal']} {_value(f['target'])}"
                    f" {verdict:8s} load {', '.join(map(str, f['load']))}"
                )


if __name__ == "__main__":
    main()
