"""The flag grammar the commands share: one-line argument errors, NAME=VALUE lists, parameter
and contact overrides, a Dask cluster's flags, a run folder named by the time.

Every flag that takes NAME=VALUE items (--param, --contact, --fixed, --axis, --at,
--budget) is added with `add_name_values`: repeatable, and each use takes one or more
items (`--param M=1 --param m=2` and `--param M=1 m=2` are the same), all read by
`name_values` (`pd_mujoco.checks.name_values`, so the library reads them the same way)."""

from __future__ import annotations

import argparse
import contextlib
import copy
import dataclasses
import math
import sys
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any, NoReturn

from .. import checks
from ..checks import name_values
from ..engines.mujoco.model import CONTACT_PRESETS, ContactSettings
from ..executor import scheduler_address
from ..params import Params
from ..provenance import command_name
from .exits import EXIT_USAGE

__all__ = [
    "OneLineParser",
    "DefaultsFormatter",
    "CONTACT_FIELDS",
    "add_name_values",
    "name_values",
    "param_overrides",
    "flag_names",
    "contact_settings",
    "add_cluster_flags",
    "cluster_workers",
    "add_run_folder_flags",
    "run_folder",
]


class DefaultsFormatter(argparse.RawDescriptionHelpFormatter):
    """Help that keeps the description's line breaks and ends each option's help with its
    default, "(default: 10)", where the option has one (not None, False, [] or a suppressed
    default) and its help does not give it already; an option without help shows its default
    alone."""

    @staticmethod
    def _has_default(action: argparse.Action) -> bool:
        default = action.default
        return bool(action.option_strings) and not (
            default is None
            or default is False
            or (isinstance(default, list) and not default)
            or default is argparse.SUPPRESS
            or (action.nargs == 0 and not isinstance(default, str))
        )

    def _format_action(self, action: argparse.Action) -> str:
        if action.help is None and self._has_default(action):
            action = copy.copy(action)
            action.help = self._default_text(action)  # argparse prints no help line for None
        return super()._format_action(action)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text.lower() or not self._has_default(action):
            return text
        return f"{text} {self._default_text(action)}".lstrip()

    @staticmethod
    def _default_text(action: argparse.Action) -> str:
        default = action.default
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else str(default)
        return f"(default: {shown.replace('%', '%%')})"


#: The `ContactSettings` fields `--contact` may set (and `preset`, which picks the base settings).
CONTACT_FIELDS = tuple(f.name for f in dataclasses.fields(ContactSettings))


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that reports a bad flag as one line on stderr, exit status 2
    (argparse's default prints the whole usage first), names the command as it was started
    (`prog="run_cycle.py"` reads "pd-run-cycle" under the installed command:
    `pd_mujoco.provenance.command_name`) and shows every option's default in `--help`
    (`DefaultsFormatter`)."""

    def __init__(self, prog: str | None = None, **kw: Any) -> None:
        kw.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(prog=None if prog is None else command_name(prog), **kw)

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")

    #: Flags that take a path: an empty one is refused by name (argparse's `type=Path` would
    #: make it '.', the current folder, and the message would name that instead).
    PATH_FLAGS = ("--out", "--profile", "--video", "--run")

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[no-untyped-def]
        words = sys.argv[1:] if args is None else list(args)
        for i, word in enumerate(words):
            flag, eq, value = word.partition("=")
            if flag in self.PATH_FLAGS and (
                (eq and not value) or (not eq and i + 1 < len(words) and words[i + 1] == "")
            ):
                self.error(f"{flag} '': an empty path; give a file or folder name")
        return super().parse_known_args(args, namespace)

    def _parse_optional(self, arg_string):  # type: ignore[no-untyped-def]
        # "-inf" and "-nan" are values (refused by the flag's own check, with its name), not
        # unknown flags that leave the flag before them "expected one argument"
        if arg_string.lower() in ("-inf", "-infinity", "-nan"):
            return None
        return super()._parse_optional(arg_string)


def add_name_values(parser: argparse.ArgumentParser, flag: str, *, metavar: str = "NAME=VALUE", **kw: Any) -> None:
    """Add `flag` as a NAME=VALUE list: repeatable, one or more items a use (default [])."""
    parser.add_argument(flag, action="extend", nargs="+", default=[], metavar=metavar, **kw)


def add_cluster_flags(
    parser: argparse.ArgumentParser, workers_help: str = "local worker processes (default: one per core)"
) -> None:
    """Add --workers (local Dask worker processes; help `workers_help`) and --scheduler (a
    running Dask scheduler's address), the flags of a command that computes on Dask; read
    them with `cluster_workers`."""
    parser.add_argument("--workers", type=int, default=None, help=workers_help)
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler (default: DASK_SCHEDULER_ADDRESS, else a local cluster)",
    )


def cluster_workers(args: argparse.Namespace) -> int | None:
    """The local cluster's worker processes (--workers, `checks.check_workers`: one per core
    if not given), or None where --scheduler (or DASK_SCHEDULER_ADDRESS) names a running
    cluster, which has its own workers: --workers beside it is refused."""
    if scheduler_address(args.scheduler) is None:
        return checks.check_workers(args.workers)
    if args.workers is not None:
        raise ValueError("--workers sets the size of a local cluster; the cluster at --scheduler has its own workers")
    return None


def add_run_folder_flags(parser: argparse.ArgumentParser, name: str, force_help: str) -> None:
    """Add --out (the output folder; without it `run_folder`'s runs/<name>-<timestamp>) and
    --force (help `force_help`)."""
    parser.add_argument("--out", type=Path, help=f"output folder (default runs/{name}-<timestamp>)")
    parser.add_argument("--force", action="store_true", help=force_help)


def run_folder(args: argparse.Namespace, name: str) -> Path:
    """The output folder: --out, else runs/<name>-YYYYmmdd-HHMMSS (local time now)."""
    return args.out or Path("runs") / time.strftime(f"{name}-%Y%m%d-%H%M%S")


def param_overrides(items: Iterable[str]) -> Params:
    """`Params.paper()` with `--param` NAME=VALUE changes (dimensional or Eq. 6 names, see
    `Params.replace`), each field and Eq. 6 group within `checks.RANGES` (a robot the engines
    cannot represent is refused with the reason before any model is built)."""
    with flag_names("--param"):
        return Params.paper().replace(**checks.no_conflicts("--param", name_values("--param", items)))


@contextlib.contextmanager
def flag_names(flag: str) -> Iterator[None]:
    """Within the block, a `Params` refusal ("Params.g = ... is out of range") names the
    command line's flag instead ("--param g = ..."): one way of naming a value per surface."""
    try:
        yield
    except ValueError as e:
        text = str(e)
        if not text.startswith("Params."):
            raise
        raise ValueError(f"{flag} {text.removeprefix('Params.')}") from None


def contact_settings(items: Iterable[str]) -> ContactSettings:
    """`ContactSettings()` with `--contact` NAME=VALUE overrides applied (types from the defaults).

    `preset=NAME` (one of `CONTACT_PRESETS`) starts from that preset instead of the default,
    wherever it appears; the other items override its fields. A tuple field takes comma-
    separated numbers, e.g. `solimp=0.9,0.95,0.001,0.5,2`; a flag true or false.

    Raises:
        ValueError: an unknown NAME or preset, a VALUE of the wrong type, or settings MuJoCo refuses.
    """
    changes: dict[str, Any] = {}
    given = name_values("--contact", items, names=("preset",) + CONTACT_FIELDS, kind=str)
    base = ContactSettings()
    if "preset" in given:
        value = given.pop("preset")
        if value not in CONTACT_PRESETS:
            raise ValueError(
                f"--contact 'preset={value}': unknown preset {value!r}; known: {', '.join(CONTACT_PRESETS)}"
            )
        base = ContactSettings.preset(value)
    for name, value in given.items():
        item = f"{name}={value}"
        kind = type(getattr(base, name))
        try:
            if kind is tuple:
                changes[name] = tuple(float(v) for v in value.split(","))
            elif kind is bool:
                changes[name] = {"true": True, "false": False}[value.lower()]
            else:
                changes[name] = kind(value)
        except (ValueError, KeyError):
            what = {tuple: "comma-separated list of numbers", bool: "true or false"}.get(kind, kind.__name__)
            raise ValueError(f"--contact {item!r}: {value!r} is not a {what}") from None
        numbers = changes[name] if kind is tuple else (changes[name],) if kind is float else ()
        if not all(math.isfinite(v) for v in numbers):
            raise ValueError(f"--contact {item!r}: {value!r} holds a number that is not finite")
    return dataclasses.replace(base, **changes)
