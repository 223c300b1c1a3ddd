"""The flag grammar the commands share: one-line argument errors, NAME=VALUE lists, parameter
and contact overrides."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

from .. import checks
from ..engines.mujoco.model import CONTACT_PRESETS, ContactSettings
from ..params import Params
from .exits import EXIT_USAGE

__all__ = ["OneLineParser", "CONTACT_FIELDS", "name_values", "param_overrides", "contact_settings", "json_text"]


#: The `ContactSettings` fields `--contact` may set (and `preset`, which picks the base settings).
CONTACT_FIELDS = tuple(f.name for f in dataclasses.fields(ContactSettings))


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that reports a bad flag as one line on stderr, exit status 2
    (argparse's default prints the whole usage first)."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def name_values(flag: str, items, *, names=None, kind=float) -> dict:
    """The repeated `flag NAME=VALUE` items as {NAME: VALUE}, VALUE converted, later items winning.

    Args:
        flag: the flag, for the messages (e.g. "--param").
        items: the strings given to it.
        names: the NAMEs allowed (None: any, left for the caller to check).
        kind: the VALUE's type (float, int, str, ...), or a mapping from NAME to type.

    Raises:
        ValueError: `flag 'item': expected NAME=VALUE[ with NAME one of ...]`, or
            `flag 'item': 'value' is not a number` (an int, ...).
    """
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or (names is not None and name not in names):
            allowed = "" if names is None else f" with NAME one of {', '.join(names)}"
            raise ValueError(f"{flag} {item!r}: expected NAME=VALUE{allowed}")
        convert = kind[name] if isinstance(kind, dict) else kind
        try:
            out[name] = convert(value)
        except ValueError:
            what = "number" if convert is float else convert.__name__
            raise ValueError(f"{flag} {item!r}: {value!r} is not a {what}") from None
    return out


def param_overrides(items) -> Params:
    """`Params.paper()` with `--param` NAME=VALUE changes (dimensional or Eq. 6 names, see
    `Params.replace`), each field and Eq. 6 group within `checks.RANGES` (a robot the engines
    cannot represent is refused with the reason before any model is built)."""
    params = Params.paper().replace(**name_values("--param", items))
    checks.check_params(params)
    return params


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
        numbers = changes[name] if kind is tuple else (changes[name],) if kind is float else ()
        if not all(math.isfinite(v) for v in numbers):
            raise ValueError(f"--contact {item!r}: {value!r} holds a number that is not finite")
    return dataclasses.replace(base, **changes)


def json_text(obj, indent: int | None = 1) -> str:
    """`obj` as strict JSON (no NaN or Infinity, which JSON does not have): a non-finite
    number becomes null; numpy scalars and arrays become numbers and lists."""
    return json.dumps(_strict(obj), indent=indent, allow_nan=False)


def _strict(obj):
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):  # numpy arrays and scalars
        return _strict(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
