"""The base of every study's summary record, the one strict-JSON writer, and `load`.

A study's summary (`summary.json`, or `crossval.json` for `scripts/crossval.py`) is one
JSON object whose `"kind"` names the study; its record class (a `Record` subclass,
registered under that kind by defining it: `class SectionV(Record, kind="run_cycle", ...)`)
mirrors the object's keys as fields, in the order they are written:

    record = SectionV.from_dict(json.loads(text), where="runs/x/summary.json")
    record.to_dict()          # the same object back, key for key
    write_summary(folder, record)

Each record class has its `SCHEMA_VERSION` (class keyword `schema_version`, 1 unless given):
every summary written so far is version 1, which records no `"schema_version"` key; a
summary that declares another version than its class's is refused (a record class that
changes its keys raises its version and writes the key).
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Self, Union

from ..io import atomic_write, read_input

__all__ = [
    "SUMMARY_FILES",
    "KINDS",
    "Record",
    "Run",
    "optional",
    "named",
    "json_text",
    "write_summary",
    "load",
]

#: File names a run's summary may have, in the order they are looked for.
SUMMARY_FILES = ("summary.json", "crossval.json")

#: kind -> its record class, in the order the classes were defined (the pages' order).
KINDS: dict[str, type[Record]] = {}


def optional(default: Any = None) -> Any:
    """A record field that is left out of the summary while it is None (a key today's
    summaries have only sometimes, e.g. Section V's `"claimed"`)."""
    return dataclasses.field(default=default, metadata={"omit_none": True})


def named(key: str) -> Any:
    """A record field written under another key than its name (a key that is a Python
    keyword, e.g. `"class"`)."""
    return dataclasses.field(metadata={"key": key})


def json_text(obj: Any, indent: int | None = 2) -> str:
    """`obj` as strict JSON (no NaN or Infinity, which JSON does not have): a non-finite
    number becomes null; numpy scalars and arrays become numbers and lists; a record
    becomes its `to_dict()`."""
    return json.dumps(_strict(obj), indent=indent, allow_nan=False)


def _strict(obj):
    if isinstance(obj, Record):
        return _strict(obj.to_dict())
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):  # numpy arrays and scalars
        return _strict(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_summary(folder: str | Path, record: Record) -> Path:
    """Write `record` into the existing `folder` as its file (`record.FILE`): strict JSON,
    indented by 2, one trailing newline; the file's path."""
    path = Path(folder) / record.FILE
    atomic_write(path, json_text(record) + "\n")
    return path


_SIMPLE: dict[str, type | tuple[type, ...]] = {
    "str": str,
    "int": int,
    "float": (int, float),
    "bool": bool,
    "dict": dict,
    "list": list,
}


def _accepts(hint: Any, value: Any) -> bool:
    """Whether `value` (parsed JSON) fits the field type `hint` (str, int, float, bool,
    dict, list, Any, and unions of them with None)."""
    if hint is Any:
        return True
    if hint is type(None):
        return value is None
    origin = typing.get_origin(hint)
    if origin in (Union, types.UnionType):
        return any(_accepts(h, value) for h in typing.get_args(hint))
    kind = _SIMPLE.get(getattr(origin or hint, "__name__", ""))
    if kind is None:
        raise TypeError(f"a record field of type {hint!r}: not one of {', '.join(_SIMPLE)}, Any, or None")
    if isinstance(value, bool) and kind is not bool:
        return False
    return isinstance(value, kind)


@dataclass(frozen=True)
class Record:
    """A study's summary record. A subclass names its study in its class statement, by
    keywords that become its class attributes: `kind` (`KIND`, the `"kind"` its summaries
    declare), `page` (`PAGE`, (file name, title) of its results page; None: no page),
    `intro` (`INTRO`, the page's opening paragraphs in markdown, lines joined by newlines;
    "" without a page), `file` (`FILE`, the summary's file name; "summary.json") and
    `schema_version` (`SCHEMA_VERSION`, the version of its keys; 1). It declares one field
    per key in the written order and defines `section(run, here)` (or `page(runs, here)`);
    defining it registers it in `KINDS`."""

    KIND: ClassVar[str]
    SCHEMA_VERSION: ClassVar[int]
    FILE: ClassVar[str]
    PAGE: ClassVar[tuple[str, str] | None]
    INTRO: ClassVar[str]

    def __init_subclass__(
        cls,
        *,
        kind: str,
        page: tuple[str, str] | None = None,
        intro: str = "",
        file: str = "summary.json",
        schema_version: int = 1,
        **kwargs,
    ):
        super().__init_subclass__(**kwargs)
        if kind in KINDS:
            raise TypeError(f"two record classes for kind {kind!r}: {KINDS[kind].__name__}, {cls.__name__}")
        cls.KIND, cls.PAGE, cls.INTRO, cls.FILE, cls.SCHEMA_VERSION = kind, page, intro, file, schema_version
        KINDS[kind] = cls

    def to_dict(self) -> dict:
        """The summary object: `"kind"` first, then each field in order (an `optional`
        field only when it is not None)."""
        out: dict[str, Any] = {"kind": self.KIND}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not (value is None and f.metadata.get("omit_none")):
                out[f.metadata.get("key", f.name)] = value
        return out

    @classmethod
    def from_dict(cls, d: dict, where: str = "summary") -> Self:
        """The record of summary object `d`. A `"kind"` other than `KIND`, another schema
        version, a missing or unknown key, or a value of the wrong type raises one
        `ValueError` naming `where` and the key."""
        if not isinstance(d, dict):
            raise ValueError(f"{where}: holds no summary object")
        if d.get("kind") != cls.KIND:
            raise ValueError(f"{where}: 'kind' is {d.get('kind')!r}, not {cls.KIND!r}")
        version = d.get("schema_version", 1)
        if version != cls.SCHEMA_VERSION:
            raise ValueError(
                f"{where}: 'schema_version' {version!r}; this package reads {cls.KIND} version {cls.SCHEMA_VERSION}"
            )
        fields = {f.metadata.get("key", f.name): f for f in dataclasses.fields(cls)}
        unknown = [k for k in d if k not in fields and k not in ("kind", "schema_version")]
        if unknown:
            raise ValueError(f"{where}: unknown key {unknown[0]!r} in a {cls.KIND} summary")
        hints = typing.get_type_hints(cls)
        values = {}
        for key, f in fields.items():
            if key not in d:
                if f.metadata.get("omit_none"):
                    continue
                raise ValueError(f"{where}: a {cls.KIND} summary without the key {key!r}")
            if not _accepts(hints[f.name], d[key]):
                shown = repr(d[key])[:60]
                raise ValueError(f"{where}: key {key!r} is of the wrong type: {shown} (not {hints[f.name]})")
            values[f.name] = d[key]
        return cls(**values)

    @classmethod
    def page(cls, runs: list[Run], here: Path) -> list[str]:
        """The markdown lines of the results page after its title, from `runs` (all of
        this kind); `here` is the page's folder (for relative links to the figures).

        A kind with a page (`PAGE`) gives its opening paragraphs (`INTRO`) and each run's
        section (`section`), or defines `page` itself."""
        if not cls.INTRO:
            raise NotImplementedError(f"{cls.__name__} has no results page")
        lines = cls.INTRO.split("\n")
        for run in runs:
            lines += run.record.section(run, here)
        return lines

    def section(self, run: Run, here: Path) -> list[str]:
        """This run's part of its kind's results page (markdown lines); `run` is this
        record's saved run (its folder and figures)."""
        raise NotImplementedError(f"{type(self).__name__} has no results page")


@dataclass(frozen=True)
class Run:
    """One saved run: its folder and its summary's record."""

    path: Path
    record: Record

    @property
    def kind(self) -> str:
        return self.record.KIND

    def figures(self) -> list[Path]:
        """The run's PNG figures, by name."""
        return sorted(self.path.glob("*.png"))


def load(folder: str | Path) -> Run:
    """The run in `folder`: its summary (the first of `SUMMARY_FILES` there) read by the
    record class of the kind it declares (`KINDS`: the study modules register theirs when
    `pd_mujoco.studies` is imported). One `ValueError` naming the folder (or file) for
    a folder without a summary, a file that is not JSON, a summary without a `"kind"` or of
    an unknown one, or a record its class refuses."""
    path = Path(folder)
    if not path.is_dir():
        raise ValueError(f"{str(path)!r} is not a folder")
    for name in SUMMARY_FILES:
        f = path / name
        if not f.is_file():
            continue
        try:
            d = json.loads(read_input(f, repr(str(f))))
        except json.JSONDecodeError as e:
            raise ValueError(f"{str(f)!r} is not JSON: {e}") from None
        if not isinstance(d, dict):
            raise ValueError(f"{str(f)!r} holds no summary object")
        kind = d.get("kind")
        if not isinstance(kind, str) or kind not in KINDS:
            known = ", ".join(sorted(KINDS))
            what = "has no 'kind'" if kind is None else f"declares the unknown kind {kind!r}"
            raise ValueError(f"{str(f)!r}: the summary {what} (known kinds: {known})")
        return Run(path, KINDS[kind].from_dict(d, where=repr(str(f))))
    raise ValueError(f"{str(path)!r} is not a run folder: none of {', '.join(SUMMARY_FILES)} in it")
