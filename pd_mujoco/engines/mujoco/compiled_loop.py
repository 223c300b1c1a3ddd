"""MuJoCo's step called from numba: a closed loop that runs without a Python call per step.

`simulate_mujoco` calls the controller, `mj_forward` and `mj_step` from Python once per
step; a compiled controller (`pd_mujoco.control_compiled`) instead runs whole chunks of steps
inside one numba function that calls MuJoCo's C library directly. This module holds what
such a loop needs from MuJoCo:

- the C functions, bound by name (`llvmlite` loads the `libmujoco` that the `mujoco` package
  itself loaded, so the loop acts on the same library and its globals) and callable from
  numba with the model's and data's addresses (`MjModel._address`, `MjData._address`);
  `step_start` and `step_finish` are `mj_step` cut in two around the record: `mj_checkPos`,
  `mj_checkVel`, `mj_forward`, `mj_checkAcc`, then the model's integrator (`mj_Euler`,
  `mj_RungeKutta`, `mj_implicit`), which is what `mj_step` runs (another integrator:
  `mj_forward`, then the whole `mj_step`, as `simulate_mujoco`). Its one forward pass
  serves the record as well, so a recorded compiled step costs one `mj_step` where the
  Python loop spends an `mj_forward` more; the states are bit for bit those of
  `mj_forward` + `mj_step` (tests/engines/test_compiled_loop.py);
- numpy views of two `mjData` fields the Python bindings give no array for, `time` and
  `warning` (found by writing a marker into each through the bindings and locating it in
  the struct's memory), so that the loop reads the time and sees at once that MuJoCo warned
  (a bad state, which MuJoCo answers by resetting the data, or a bad control);
- `record_row`, the row `simulate_mujoco` records, and `simulate_compiled`, the driver that
  sets a run up as `simulate_mujoco` does (start state, memory check, record), calls a
  compiled chunk function over the steps (a chunk at a time, for `on_step`) and stops on a
  warning exactly where `simulate_mujoco` does, with the same `SimulationDiverged`.
"""

from __future__ import annotations

import ctypes
import glob
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

import llvmlite.binding as llvm
import mujoco
import numpy as np
from numba import njit, types

from ...trajectory import Trajectory
from .model import Robot
from .run import SimulationDiverged, capture_mujoco_warnings, divergence_of, prepared_run

if TYPE_CHECKING:
    from ..setup import RunSetup

__all__ = ["step_start", "step_finish", "record_row", "field_views", "simulate_compiled", "CHUNK_STEPS"]

#: Steps per call of a compiled chunk: `on_step` is called between chunks.
CHUNK_STEPS = 4096


def _library() -> str:
    """Path of the libmujoco the `mujoco` package loads."""
    found = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not found:
        raise ImportError(f"no libmujoco.so* beside the mujoco package in {os.path.dirname(mujoco.__file__)}")
    return found[0]


llvm.load_library_permanently(_library())
_mm = types.void(types.intp, types.intp)
_check_pos = types.ExternalFunction("mj_checkPos", _mm)
_check_vel = types.ExternalFunction("mj_checkVel", _mm)
_check_acc = types.ExternalFunction("mj_checkAcc", _mm)
_forward = types.ExternalFunction("mj_forward", _mm)
_euler = types.ExternalFunction("mj_Euler", _mm)
_implicit = types.ExternalFunction("mj_implicit", _mm)
_runge_kutta = types.ExternalFunction("mj_RungeKutta", types.void(types.intp, types.intp, types.intc))
_step = types.ExternalFunction("mj_step", _mm)
_EULER, _RK4 = int(mujoco.mjtIntegrator.mjINT_EULER), int(mujoco.mjtIntegrator.mjINT_RK4)
#: The integrators whose step `step_start` + `step_finish` split around the record.
_SPLIT = (_EULER, _RK4, int(mujoco.mjtIntegrator.mjINT_IMPLICIT), int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST))
_THETA, _X, _VX, _VZ, _VTHETA = Robot.QPOS_THETA, Robot.QPOS_X, Robot.QVEL_X, Robot.QVEL_Z, Robot.QVEL_THETA
_U, _UM, _UMR, _STICK_RATIO = Robot.CTRL_TORQUE, Robot.CTRL_MOTOR_ANGLE, Robot.CTRL_MOTOR_RATE, Robot.STICK_RATIO


@njit(cache=True)
def step_start(m, d, integrator):
    """`mj_step`'s checks and forward pass at the current state and controls (m, d: the
    model's and data's addresses; integrator: `model.opt.integrator`). For an integrator
    other than Euler, RK4, implicit and implicitfast only the forward pass (for the record):
    `step_finish` then takes the whole `mj_step`."""
    if integrator in _SPLIT:
        _check_pos(m, d)
        _check_vel(m, d)
        _forward(m, d)
        _check_acc(m, d)
    else:
        _forward(m, d)


@njit(cache=True)
def step_finish(m, d, integrator):
    """`mj_step`'s integration after `step_start`."""
    if integrator == _RK4:
        _runge_kutta(m, d, 4)
    elif integrator == _EULER:
        _euler(m, d)
    elif integrator in _SPLIT:  # implicit and implicitfast
        _implicit(m, d)
    else:
        _step(m, d)


@njit(cache=True)
def forward(m, d):
    """`mj_forward` (the last row of a run, after which no step is taken)."""
    _forward(m, d)


@njit(cache=True)
def warnings_given(warning):
    """How many warnings MuJoCo has counted: the sum of the `number` fields of the (2 n,)
    int32 view of `mjData.warning` (lastinfo, number pairs)."""
    total = 0
    for k in range(1, warning.shape[0], 2):
        total += warning[k]
    return total


@njit(cache=True)
def record_row(rec, r, t, qpos, qvel, ctrl, qfrc_constraint, mu):
    """Write row r of the (n, 11) record as `simulate_mujoco` does: t, theta, theta', x, x',
    the controls, the floor's normal and friction forces [N] and whether it sticks
    (`Robot.sticks`)."""
    n = qfrc_constraint[_VZ]
    f = qfrc_constraint[_VX]
    rec[r, 0] = t
    rec[r, 1] = qpos[_THETA]
    rec[r, 2] = qvel[_VTHETA]
    rec[r, 3] = qpos[_X]
    rec[r, 4] = qvel[_VX]
    rec[r, 5] = ctrl[_U]
    rec[r, 6] = ctrl[_UM]
    rec[r, 7] = ctrl[_UMR]
    rec[r, 8] = n
    rec[r, 9] = f
    rec[r, 10] = 1.0 if n > 0 and mu > 0 and abs(f) < _STICK_RATIO * mu * n else 0.0


def _locate(data: mujoco.MjData, marker: bytes, span: int) -> int:
    """Byte offset of `marker`, just written into one field of `data`, in the mjData struct."""
    raw = ctypes.string_at(data._address, span)
    at = raw.find(marker)
    if at < 0 or raw.find(marker, at + 1) >= 0:
        raise RuntimeError("cannot locate an mjData field in this MuJoCo build; run the Python loop instead")
    return at


def field_views(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """(time (1,) float64, warning (2 n,) int32 lastinfo / number pairs): writable numpy views
    of `data`'s `time` and `warning` fields, located by writing a marker into each. Both lie
    in the struct before `energy` (mjdata.h), whose array view bounds the search."""
    span = data.energy.ctypes.data - data._address
    if not 0 < span < 1 << 24:
        raise RuntimeError(f"mjData.energy lies {span} bytes from the struct's start; run the Python loop instead")
    saved_time = data.time
    data.time = 0.6180339887498949 * np.pi
    t_at = _locate(data, np.float64(data.time).tobytes(), span)
    data.time = saved_time
    nwarn = len(data.warning)
    saved = (data.warning[0].lastinfo, data.warning[0].number)
    data.warning[0].lastinfo, data.warning[0].number = 0x5A5A5A5, 0x1C3B2A1
    w_at = _locate(data, np.array([0x5A5A5A5, 0x1C3B2A1], dtype=np.int32).tobytes(), span)
    data.warning[0].lastinfo, data.warning[0].number = saved
    time = np.ctypeslib.as_array((ctypes.c_double * 1).from_address(data._address + t_at))
    warning = np.ctypeslib.as_array((ctypes.c_int32 * (2 * nwarn)).from_address(data._address + w_at))
    return time, warning


#: A compiled chunk: chunk(m, d, integrator, i0, i1, nsteps, record_every, rec, r, views,
#: *args) -> (rows, step reached, its time, whether MuJoCo warned); `simulate_compiled` passes
#: views = (time, warning, qpos, qvel, ctrl, qfrc_constraint, mu) after r.
Chunk = Callable[..., tuple]


def simulate_compiled(
    setup: RunSetup,
    chunk: Chunk,
    args: tuple,
    *,
    model: mujoco.MjModel | None = None,
    record_every: int = 1,
    on_step: Callable[[int, int], None] | None = None,
    on_divergence: str = "raise",
    reference: Callable[[], Trajectory],
) -> Trajectory:
    """`simulate_mujoco` with a compiled controller: the same run, record and divergence
    handling, the steps taken by `chunk` (a numba function, see `Chunk`) `CHUNK_STEPS` at a
    time, `args` its controller's arguments. `on_step(done, total)` is called after each
    chunk rather than each step. `reference()` runs the same with `simulate_mujoco`: what
    is returned where MuJoCo gave a warning that it does not count in mjData (the compiled
    loop sees it only at the chunk's end; the Python loop stops at its step)."""
    model, nsteps, robot, rec = prepared_run(setup, model, record_every, on_divergence)
    data = robot.data
    time, warning = field_views(data)
    views = (time, warning, data.qpos, data.qvel, data.ctrl, data.qfrc_constraint, robot.mu)
    m, d, integrator = model._address, data._address, int(model.opt.integrator)
    r, i, divergence = 0, 0, None
    with capture_mujoco_warnings() as caught:
        while i <= nsteps:
            end = min(i + CHUNK_STEPS, nsteps + 1)
            r, i, t, warned = chunk(m, d, integrator, i, end, nsteps, record_every, rec, r, *views, *args)
            if caught and not warned:
                return reference()
            if warned:
                divergence = divergence_of(model, data, t, caught)
                r = int(np.searchsorted(rec[:r, 0], t))  # keep the rows before t
                break
            if on_step is not None:
                on_step(i - 1, nsteps)
    traj = Trajectory.from_array(
        rec[:r], setup.system_params, system=setup.system, engine="mujoco", divergence=divergence
    )
    if divergence is not None and on_divergence == "raise":
        raise SimulationDiverged(divergence, traj)
    return traj
