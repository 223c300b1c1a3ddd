"""The journal that lets an interrupted `optimize_gait.py` study resume (`--resume DIR`).

A study is a sequence of stages of independent searches (`pd_mujoco.design.study.run_study`:
up the bounds, down the bounds, refinement rounds), each deterministic given the study's
arguments (its searches' seeds come from one `SeedSequence`). While a run of
`optimize_gait.py --out DIR` lasts, each finished stage's searches are kept in a hidden
folder beside DIR, `.DIR.journal/` (the run's arguments in `run.json`, one pickle a stage,
each written atomically), and the folder is removed once DIR is written. After Ctrl-C,
SIGTERM or a crash, `optimize_gait.py --resume DIR` runs the same arguments again, takes
the kept stages from the journal and computes the rest: its summary.json is the one the
uninterrupted run would have written (apart from the provenance's date and the wall time).

The journal is this package's own file, read back only from the folder beside DIR (pickle:
give --resume only folders your own runs wrote).
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..folders import note_written
from ..io import atomic_write, read_input

__all__ = ["StudyJournal", "journal_path"]


def journal_path(out: str | os.PathLike) -> Path:
    """The journal folder of the study written to `out`: `.<name>.journal` beside it."""
    path = Path(os.path.abspath(out))
    return path.parent / f".{path.name}.journal"


class StudyJournal:
    """The finished stages of one study: call it as `run_study`'s `journal(stage, compute)`.

    Attributes:
        folder: the journal folder (`journal_path(out)`).
        argv: the study's arguments (with its --out), as the first run was given them.
    """

    RUN_FILE = "run.json"

    def __init__(self, folder: Path, argv: list[str], shown: str):
        self.folder, self.argv, self._shown, self._noted = folder, argv, shown, False

    @classmethod
    def start(cls, out: str | os.PathLike, argv: list[str], *, force: bool = False) -> StudyJournal:
        """A new journal for a fresh study of `out` with arguments `argv` (called with `out`
        claimed); its folder is made when the first stage finishes, so a study refused or
        interrupted before then leaves nothing. An interrupted study's journal there is
        refused (it would be lost) unless `force`, which removes it."""
        folder = journal_path(out)
        if folder.exists():
            if not force:
                raise ValueError(
                    f"--out {str(out)!r}: an interrupted study of it is kept in {str(folder)!r}; continue it with "
                    f"--resume {str(out)!r}, or pass --force to start afresh (and drop it)"
                )
            shutil.rmtree(folder)
        return cls(folder, list(argv), str(out))

    @classmethod
    def open(cls, out: str | os.PathLike) -> StudyJournal:
        """The journal an interrupted study of `out` left.

        Raises:
            ValueError: no journal beside `out` (never interrupted, or already finished), a
                damaged one, or one started from another folder (its relative paths would
                name other files).
        """
        folder = journal_path(out)
        run = folder / cls.RUN_FILE
        if not run.is_file():
            raise ValueError(
                f"--resume {str(out)!r}: no interrupted study of it ({str(folder)!r} does not exist: "
                "the study finished, or never started)"
            )
        try:
            record = json.loads(read_input(run, repr(str(run))))
            argv, cwd = [str(a) for a in record["argv"]], str(record["cwd"])
        except (ValueError, KeyError, TypeError) as err:
            raise ValueError(
                f"--resume {str(out)!r}: {str(run)!r} is damaged ({err}); start afresh with --force"
            ) from None
        if os.path.abspath(cwd) != os.getcwd():
            raise ValueError(f"--resume {str(out)!r}: the study was started in {cwd!r}; resume it from there")
        return cls(folder, argv, str(out))

    def _stage_file(self, index: str) -> Path:
        return self.folder / f"stage-{index}.pkl"

    def __call__(self, stage: str, compute: Callable[[], Any]) -> Any:
        """The searches of `stage` ("NN label"): kept ones if this stage finished before,
        else `compute()`'s, kept before they are returned."""
        path = self._stage_file(stage.split(" ", 1)[0])
        if path.is_file():
            with open(path, "rb") as f:
                kept_stage, searches = pickle.load(f)
            if kept_stage != stage:
                raise ValueError(
                    f"--resume {self._shown!r}: the journal's stage {kept_stage!r} is not this study's "
                    f"{stage!r} (another version of the package?); start afresh with --force"
                )
            return searches
        searches = compute()
        if not self.folder.is_dir():  # the first finished stage: the journal begins
            self.folder.mkdir()
            run = {"argv": self.argv, "cwd": os.getcwd()}
            atomic_write(self.folder / self.RUN_FILE, json.dumps(run, indent=1) + "\n")
        atomic_write(path, pickle.dumps((stage, searches)))
        if not self._noted:  # the interrupt line says what is kept, and how to go on
            note_written(f"{self.folder} (the finished searches: optimize_gait.py --resume {self._shown})")
            self._noted = True
        return searches

    def remove(self) -> None:
        """Drop the journal (the study's folder is written)."""
        shutil.rmtree(self.folder, ignore_errors=True)
