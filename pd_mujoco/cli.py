"""What the command-line scripts share: an argument parser whose errors are one line,
`--contact NAME=VALUE` overrides of the MuJoCo contact settings, and result folders that
appear whole or not at all."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import shutil
import tempfile
from pathlib import Path

from .model import CONTACT_PRESETS, ContactSettings

__all__ = ["OneLineParser", "CONTACT_FIELDS", "contact_settings", "staged_folder"]

#: The `ContactSettings` fields `--contact` may set (and `preset`, which picks the base settings).
CONTACT_FIELDS = tuple(f.name for f in dataclasses.fields(ContactSettings))


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that reports a bad flag as one line on stderr, exit status 2
    (argparse's default prints the whole usage first)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def contact_settings(items) -> ContactSettings:
    """`ContactSettings()` with `--contact` NAME=VALUE overrides applied (types from the defaults).

    `preset=NAME` (one of `CONTACT_PRESETS`) starts from that preset instead of the default,
    wherever it appears; the other items override its fields. A tuple field takes comma-
    separated numbers, e.g. `solimp=0.9,0.95,0.001,0.5,2`; a flag true or false.

    Raises:
        ValueError: an unknown NAME or preset, a VALUE of the wrong type, or settings MuJoCo refuses.
    """
    changes = {}
    base = ContactSettings()
    for item in items:
        name, sep, value = item.partition("=")
        if sep and name == "preset":
            if value not in CONTACT_PRESETS:
                raise ValueError(f"--contact {item!r}: unknown preset {value!r}; known: {', '.join(CONTACT_PRESETS)}")
            base = ContactSettings.preset(value)
            continue
        if not sep or name not in CONTACT_FIELDS:
            raise ValueError(f"--contact {item!r}: expected NAME=VALUE with NAME one of preset, {', '.join(CONTACT_FIELDS)}")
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
    return dataclasses.replace(base, **changes)


@contextlib.contextmanager
def staged_folder(out):
    """Write a result folder whole or not at all.

    Yields a new hidden folder beside `out` to write into. When the block ends normally the
    folder takes the permissions of a plain `mkdir` and replaces `out` (callers refuse an
    existing `out` unless asked to replace it, before they get here); when it raises, the
    folder is removed and `out` is left as it was.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private (0700)
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
