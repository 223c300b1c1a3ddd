"""Run folders: what `scripts/run_cycle.py --out DIR` writes and `scripts/render_video.py
--run DIR` reads back.

    DIR/summary.json               "params" (M, m, l, g, mu, k, c in SI), "profile" (one
                                   `Profile.to_dict()` or `Gait` dict per run label), and
                                   whatever else the writer adds (metrics, engine, ...)
    DIR/trajectory_<label>.csv     one `Trajectory.to_csv` per run label (a system, or
                                   "series" for a series gait on the viscoelastic model),
                                   with the target's theta_d_rad and theta_dot_d_rad_per_s

The figures a script puts beside them are its own business.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .params import PARAM_FIELDS, SYSTEMS, Params
from .targets.eq8 import Profile
from .trajectory import Trajectory
from .io import atomic_write

__all__ = ["SUMMARY_FILE", "trajectory_file", "save_run", "load_run"]

#: The summary's file name in a run folder.
SUMMARY_FILE = "summary.json"


def trajectory_file(label: str) -> str:
    """The trajectory CSV's file name of run `label` (e.g. "trajectory_pdc.csv")."""
    return f"trajectory_{label}.csv"


def save_run(directory, summary: dict, trajectories: dict, targets: dict) -> None:
    """Write a run folder's files into the existing folder `directory`.

    Args:
        directory: where to write (e.g. the temporary folder of `cli.staged_folder`).
        summary: the JSON-able summary (NaN refused); it should hold "params" and "profile".
        trajectories: {label: Trajectory}.
        targets: {label: Profile or Gait} whose angle(t) and velocity(t) [rad, rad/s] are
            written beside each trajectory.
    """
    directory = Path(directory)
    atomic_write(directory / SUMMARY_FILE, json.dumps(summary, indent=2, allow_nan=False) + "\n")
    for label, traj in trajectories.items():
        target = targets[label]
        traj.to_csv(directory / trajectory_file(label),
                    extra={"theta_d_rad": target.angle(traj.t), "theta_dot_d_rad_per_s": target.velocity(traj.t)})


def load_run(directory, systems=SYSTEMS):
    """Read a run folder: ({system: Trajectory}, profile or None).

    The summary's "params" give each record its parameters (`Params.for_system`). A
    "profile" entry (one profile, or one per system: the first requested system's is used)
    is rebuilt with `pd_mujoco.targets.eq8.Profile.from_dict`, for the phase overlay of a video.
    Missing, unreadable or truncated files, rows with non-finite values, or missing systems
    raise one `ValueError` naming them.
    """
    directory = Path(directory)
    summary_path = directory / SUMMARY_FILE
    if not summary_path.is_file():
        raise ValueError(f"{str(directory)!r} is not a run folder: no {SUMMARY_FILE} in it")
    try:
        summary = json.loads(summary_path.read_text())
        params = Params(**{k: summary["params"][k] for k in PARAM_FIELDS})
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{summary_path}: no usable 'params' ({', '.join(PARAM_FIELDS)}): {err}") from None
    trajectories = {}
    for system in systems:
        if system not in SYSTEMS:
            raise ValueError(f"unknown system {system!r}; known: {SYSTEMS}")
        path = directory / trajectory_file(system)
        if not path.is_file():
            raise ValueError(f"run folder {str(directory)!r} has no {path.name} for system {system!r}")
        try:
            traj = Trajectory.from_csv(path, params.for_system(system), system=system)
        except ValueError as err:  # numpy's messages (a truncated row, ...) do not name the file
            raise ValueError(str(err) if str(path) in str(err) else f"{str(path)!r}: {err}") from None
        if not (np.all(np.isfinite(traj.theta)) and np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.t))):
            raise ValueError(f"{str(path)!r}: rows with non-finite t, theta or x (a run that diverged?)")
        trajectories[system] = traj
    profile = None
    entry = summary.get("profile")
    if isinstance(entry, dict) and entry:
        if all(isinstance(v, dict) for v in entry.values()):  # one profile per system
            entry = entry.get(systems[0], next(iter(entry.values())))
        profile = Profile.from_dict(entry)
    return trajectories, profile
