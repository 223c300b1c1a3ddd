"""Run folders: what `scripts/run_cycle.py --out DIR` writes and `scripts/render_video.py
--run DIR` reads back.

    DIR/summary.json               the run's record (`pd_mujoco.studies.section_v.SectionV`,
                                   written by the command): "params" (M, m, l, g, mu, k, c
                                   in SI), "profile" (one target record, `Target.to_dict()`,
                                   per run label), metrics, engine, ...
    DIR/trajectory_<label>.csv     one `Trajectory.to_csv` per run label (`RUN_LABELS`: a
                                   system, or "series" for a series gait on the viscoelastic
                                   model), with the target's theta_d_rad and
                                   theta_dot_d_rad_per_s (the motor angle's, for a target
                                   that drives the motor)

The figures a script puts beside them are its own business.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .params import PARAM_FIELDS, SYSTEMS, Params
from .targets.gait import design_system
from .targets.records import target_from_dict
from .targets.target import Target, check_target
from .trajectory import Trajectory

__all__ = ["SUMMARY_FILE", "RUN_LABELS", "label_system", "trajectory_file", "save_run", "load_run"]

#: The summary's file name in a run folder.
SUMMARY_FILE = "summary.json"
#: The labels of a run folder's runs: a system, or "series" (a series gait, run on the
#: viscoelastic model).
RUN_LABELS = SYSTEMS + ("series",)


def label_system(label: str) -> str:
    """The model a run label runs on (the label itself, "viscoelastic" for "series"); an
    unknown label raises ValueError naming it."""
    if label not in RUN_LABELS:
        raise ValueError(f"unknown run label {label!r}; known: {', '.join(RUN_LABELS)}")
    return design_system(label)


def trajectory_file(label: str) -> str:
    """The trajectory CSV's file name of run `label` (e.g. "trajectory_pdc.csv")."""
    return f"trajectory_{label}.csv"


def save_run(directory: str | Path, trajectories: dict, targets: dict) -> None:
    """Write a run folder's trajectories into the existing folder `directory` (its
    summary.json is the command's record, `pd_mujoco.studies.record.write_summary`).

    Args:
        directory: where to write (e.g. the temporary folder of `folders.staged_folder`).
        trajectories: {label: Trajectory}, labels from `RUN_LABELS`, each run on its
            label's model (`label_system`).
        targets: {label: Target} whose angle(t) and velocity(t) [rad, rad/s] are written
            beside each trajectory.
    Raises ValueError (before anything is written) for an unknown label, a trajectory of
    another model than its label's, or a missing target.
    """
    for label, traj in trajectories.items():
        system = label_system(label)
        if traj.system != system:
            raise ValueError(f"run {label!r} must be a {system} trajectory, got a {traj.system} one")
        if label not in targets:
            raise ValueError(f"run {label!r} has no target")
        check_target(targets[label], f"targets[{label!r}]")
    directory = Path(directory)
    for label, traj in trajectories.items():
        target = targets[label]
        traj.to_csv(
            directory / trajectory_file(label),
            extra={"theta_d_rad": target.angle(traj.t), "theta_dot_d_rad_per_s": target.velocity(traj.t)},
        )


def load_run(directory: str | Path, systems: Sequence[str] = SYSTEMS) -> tuple[dict[str, Trajectory], Target | None]:
    """Read a run folder: ({label: Trajectory}, target or None), for the labels `systems`
    (from `RUN_LABELS`: the systems, or "series").

    The summary's "params" give each record its parameters (`Params.for_system` of the
    label's model, `label_system`). A "profile" entry (one target record, or one per label:
    the first requested label's is used) is rebuilt with
    `pd_mujoco.targets.records.target_from_dict` (an Eq. 8 profile, a gait or an excitation),
    for the phase overlay of a video. Missing, unreadable or truncated files, rows with
    non-finite values, or unknown or missing labels raise one `ValueError` naming them.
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
    for label in systems:
        system = label_system(label)
        path = directory / trajectory_file(label)
        if not path.is_file():
            raise ValueError(f"run folder {str(directory)!r} has no {path.name} for run {label!r}")
        traj = Trajectory.from_csv(path, params.for_system(system), system=system)  # names the file
        if not (np.all(np.isfinite(traj.theta)) and np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.t))):
            raise ValueError(f"{str(path)!r}: rows with non-finite t, theta or x (a run that diverged?)")
        trajectories[label] = traj
    target = None
    entry = summary.get("profile")
    if isinstance(entry, dict) and entry:
        if all(isinstance(v, dict) for v in entry.values()):  # one target per label
            entry = entry.get(systems[0], next(iter(entry.values())))
        try:
            target = target_from_dict(entry, params.for_system(label_system(systems[0])))
        except (ValueError, TypeError) as err:
            raise ValueError(f"{summary_path}: its 'profile' is no target: {err}") from None
    return trajectories, target
