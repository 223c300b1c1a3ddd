"""Checks of one value: each refuses a bad value with one `ValueError` that names it (by
the keyword it was given under) and returns the value converted."""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable
from numbers import Integral, Real
from typing import Any


def _one_or_many(values: dict, check):
    if not values:
        raise TypeError("pass at least one NAME=VALUE keyword")
    out = tuple(check(name, value) for name, value in values.items())
    return out[0] if len(out) == 1 else out


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a finite number, got {value!r} ({type(value).__name__})")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


def finite(**values: object) -> Any:
    """Each value as a float; refuses NaN, +-inf, bools and non-numbers.

    Returns the float for one keyword, a tuple (in keyword order) for several."""
    return _one_or_many(values, _finite)


def positive(*, allow_inf: bool = False, **values: object) -> Any:
    """Each value as a finite float > 0 (see `finite`); with `allow_inf`, +inf passes too."""

    def check(name, value):
        value = (
            float(value) if allow_inf and not isinstance(value, bool) and value == math.inf else _finite(name, value)
        )
        if value <= 0:
            raise ValueError(f"{name} must be positive, got {value!r}")
        return value

    return _one_or_many(values, check)


def non_negative(**values: object) -> Any:
    """Each value as a finite float >= 0 (see `finite`)."""

    def check(name, value):
        value = _finite(name, value)
        if value < 0:
            raise ValueError(f"{name} must be >= 0, got {value!r}")
        return value

    return _one_or_many(values, check)


def integer(*, minimum: int | None = None, maximum: int | None = None, **values: object) -> Any:
    """Each value as an int in [minimum, maximum] (either bound optional); refuses bools,
    floats and non-numbers."""

    def check(name, value):
        if isinstance(value, bool) or not isinstance(value, Integral):
            raise ValueError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
        value = int(value)
        if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
            lo = "" if minimum is None else f">= {minimum}"
            hi = "" if maximum is None else f"<= {maximum}"
            raise ValueError(f"{name} must be an integer {' and '.join(s for s in (lo, hi) if s)}, got {value!r}")
        return value

    return _one_or_many(values, check)


def one_of(choices: Iterable[object], **values: object) -> Any:
    """Each value, which must be one of `choices` (compared with ==; bools are not numbers)."""
    choices = tuple(choices)

    def check(name, value):
        if isinstance(value, bool) != any(isinstance(c, bool) for c in choices) or value not in choices:
            raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
        return value

    return _one_or_many(values, check)


def instance(kind: type | tuple[type, ...], **values: object) -> Any:
    """Each value, which must be an instance of `kind` (a type or tuple of types)."""

    def check(name, value):
        if not isinstance(value, kind):
            want = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
            raise ValueError(f"{name} must be a {want}, got {type(value).__name__}")
        return value

    return _one_or_many(values, check)


def name_values(
    flag: str,
    items: Iterable[str],
    *,
    names: Collection[str] | None = None,
    kind: type | dict[str, type] = float,
    form: str = "NAME=VALUE",
) -> dict:
    """The `NAME=VALUE` items given to `flag` as {NAME: VALUE}, VALUE converted (the one
    reader of NAME=VALUE lists: flags, and the library's axis specs); a NAME given twice is
    refused (which one was meant?).

    Args:
        flag: the flag, for the messages (e.g. "--param").
        items: the strings given to it.
        names: the NAMEs allowed (None: any, left for the caller to check).
        kind: the VALUE's type (float, int, str, ...), or a mapping from NAME to type.
        form: the item's form, for the message (e.g. "NAME=START:STOP:NUM").

    Raises:
        ValueError: `flag 'item': expected NAME=VALUE[ with NAME one of ...]`,
            `flag 'item': 'value' is not a number` (an int, ...), or `flag 'item': NAME is
            given twice (...)`.
    """
    out: dict[str, Any] = {}
    first: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or (names is not None and name not in names):
            allowed = "" if names is None else f" with NAME one of {', '.join(names)}"
            raise ValueError(f"{flag} {item!r}: expected {form}{allowed}")
        if name in first:
            raise ValueError(f"{flag} {item!r}: {name} is given twice ({first[name]!r} before); give it once")
        first[name] = item
        convert = kind[name] if isinstance(kind, dict) else kind
        try:
            out[name] = convert(value)
        except ValueError:
            what = "number" if convert is float else convert.__name__
            raise ValueError(f"{flag} {item!r}: {value!r} is not a {what}") from None
    return out


#: Eq. 6 groups and the field each one sets (`Params.replace`): giving both is a conflict.
_GROUP_FIELD = {"lambda_": "M", "rho": "k", "nu": "c"}


def no_conflicts(flag: str, given: dict) -> dict:
    """`given` ({NAME: VALUE} of `flag`), refused if it sets an Eq. 6 group and the field
    the group fixes (rho and k, nu and c, lambda_ and M): one of them would be dropped.

    Raises:
        ValueError: "<flag> rho and k: rho fixes k (...); give one of them"."""
    for group, field in _GROUP_FIELD.items():
        if group in given and field in given:
            raise ValueError(
                f"{flag} {group}={given[group]!r} and {field}={given[field]!r}: {group} fixes {field} "
                f"(Eq. 6), so one of them would be dropped; give one of them"
            )
    return given
