"""MkDocs hook: each command's reference, generated from its argument parser at build time.

A line `<!-- command-help: SCRIPT [SUBCOMMAND] -->` in a page becomes the `--help` text of
`scripts/SCRIPT` (of its SUBCOMMAND, if given), run in-process: the text cannot drift from
the parser. A script that cannot print its help fails the build. A line `<!-- flag-ranges -->`
becomes the table of ranges every numeric flag and Params field is checked against
(`pd_mujoco.checks.RANGES`, through `checks.flag_reference()`).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import re
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MARKER = re.compile(r"^<!-- command-help: (\S+\.py)((?: \S+)*) -->$", re.MULTILINE)
#: The columns of a code block in the page's content column at 1280 px (the browser test,
#: tests/test_site.py, checks that no line of it scrolls).
HELP_COLUMNS = 80


def command_help(script: str, args: list[str]) -> str:
    """The text `python scripts/<script> <args> --help` prints (at `HELP_COLUMNS` columns)."""
    path = ROOT / "scripts" / script
    spec = importlib.util.spec_from_file_location(f"_pd_mujoco_help_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = io.StringIO()
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(HELP_COLUMNS)
    try:
        with contextlib.redirect_stdout(out):
            try:
                module.main([*args, "--help"])
            except SystemExit as e:
                if e.code not in (0, None):
                    raise RuntimeError(f"scripts/{script} {' '.join(args)} --help exited with {e.code}") from None
    finally:
        if old is None:
            os.environ.pop("COLUMNS")
        else:
            os.environ["COLUMNS"] = old
    text = _fit(out.getvalue())
    if "usage:" not in text:
        raise RuntimeError(f"scripts/{script} {' '.join(args)} --help printed no usage")
    return text


def _fit(text: str) -> str:
    """`text` with every line longer than `HELP_COLUMNS` wrapped at its spaces, the rest of
    the line indented like it (argparse wraps neither a description nor a long metavar)."""
    lines = []
    for line in text.splitlines():
        if len(line) <= HELP_COLUMNS:
            lines.append(line)
            continue
        indent = " " * (len(line) - len(line.lstrip()))
        lines += textwrap.wrap(
            line,
            HELP_COLUMNS,
            subsequent_indent=indent + "  ",
            break_long_words=False,
            break_on_hyphens=False,
        )
    return "\n".join(lines) + "\n"


def flag_ranges() -> str:
    """`checks.flag_reference()` as a markdown table."""
    from pd_mujoco.checks import flag_reference

    def cell(text) -> str:
        return str(text).replace("|", "\\|")

    rows = ["| name | range | why |", "| --- | --- | --- |"]
    rows += [f"| `{r['name']}` | {cell(r['range'])} | {cell(r['why'])} |" for r in flag_reference()]
    return "\n".join(rows)


def on_page_markdown(markdown, page, config, files):
    def replace(m):
        return "```text\n" + command_help(m.group(1), m.group(2).split()).rstrip() + "\n```"

    return MARKER.sub(replace, markdown).replace("<!-- flag-ranges -->", flag_ranges())
