"""The MuJoCo side of the sweeps (`pd_mujoco.engines.sweeps.run_mujoco`): the FULLPHYSICS
state at a start, its section in non-dimensional units, the steps per excitation period,
and one group of same-size models rolled out together (`mujoco.rollout`) with the floor's
touch sensor, the base height and, when asked, a Benettin twin per case."""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from ...params import Params
from .. import benettin as B
from .model import Robot
from .run import capture_mujoco_warnings, step_times

__all__ = ["FLOOR_NORMAL_SENSOR", "initial_state", "to_section", "mujoco_steps_per_period", "rollout_group"]

#: The touch sensor (models/pd_viscoelastic.xml) that reads the floor's normal force [N].
FLOOR_NORMAL_SENSOR = "floor_normal"
STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
#: Where a FULLPHYSICS row [t, x, z, theta, x', z', theta'] keeps its positions and velocities.
QPOS, QVEL = 1, 4


def initial_state(model: mujoco.MjModel, theta0: float, y0=None, params: Params | None = None) -> np.ndarray:
    """FULLPHYSICS state at rest at theta0, or at the non-dimensional y0 = (theta, theta', X, X')."""
    robot = Robot(model)
    if y0 is None:
        robot.reset(theta=theta0)
    else:
        assert params is not None
        theta, theta_dot, x, x_dot = params.nondimensional().state_to_si(*(float(v) for v in y0))
        robot.reset(theta=theta, theta_dot=theta_dot, x=x, x_dot=x_dot)
    state = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, robot.data, state, STATE_SPEC)
    return state


def to_section(states: np.ndarray, params: Params) -> np.ndarray:
    """FULLPHYSICS rows (..., 7) = [t, x, z, theta, x', z', theta'] -> (..., 4) non-dimensional."""
    return np.stack(
        params.nondimensional().state_to_tau(
            states[..., QPOS + Robot.QPOS_THETA],
            states[..., QVEL + Robot.QVEL_THETA],
            states[..., QPOS + Robot.QPOS_X],
            states[..., QVEL + Robot.QVEL_X],
        ),
        axis=-1,
    )


def mujoco_steps_per_period(period: float, timestep: float) -> int:
    """The fewest whole steps per excitation period that are no longer than `timestep`, even
    (so that half a period is whole steps too)."""
    n = max(1, int(math.ceil(period / timestep - 1e-9)))
    return n + n % 2


def divergence(full: np.ndarray, cases, caught: list) -> ValueError:
    """The error for a chunk in which MuJoCo warned: the first case whose time went back
    (MuJoCo reset it) or whose state is not finite, and when [s]."""
    for b in range(full.shape[0]):
        t = full[b, :, 0]
        bad = np.flatnonzero(~(np.diff(t) > 0) | ~np.all(np.isfinite(full[b, 1:]), axis=1))
        if bad.size:
            c = cases[b % len(cases)]
            p = ", ".join(f"{k}={v:g}" for k, v in c.physical.as_dict().items())
            return ValueError(
                f"MuJoCo diverged at t = {t[bad[0]]:.6g} s on h = {c.excitation.h:g}, "
                f"omega = {c.excitation.omega:g} ({p}): {caught[0]}"
            )
    return ValueError(f"MuJoCo warned during the sweep: {caught[0]}")


class GroupRun(NamedTuple):
    """One rollout group's results, per member b (B members)."""

    sections: np.ndarray  # (B, n_periods + 1, 4) Eq. 7 sections
    lyapunov: np.ndarray  # (B,) [1/tau], NaN where not measured
    left_floor: np.ndarray  # (B,) bool
    last_state: np.ndarray  # (B, nstate) the rollout state at the last section
    min_normal_force: np.ndarray  # (B,) smallest floor normal force [N]
    first_liftoff_step: np.ndarray  # (B,) first step off the floor (-1: none)


def rollout_group(pool, models, cases, init, n_transient, n_periods, lyapunov, nthread, chunk_steps):
    """Roll out one group of cases; sections at whole periods (see `run_mujoco`): a `GroupRun`."""
    nb = len(models)
    periods = np.array([c.excitation.period(c.physical) for c in cases])
    spp = np.array([int(round(T / m.opt.timestep)) for T, m in zip(periods, models)])
    dts = periods / spp
    if lyapunov:  # renormalise the twins at whole periods, as the kernel does
        chunk_steps = max(1, chunk_steps // spp[0]) * spp[0]
    k_sec = [(n_transient + np.arange(n_periods + 1)) * n for n in spp]  # section step indices
    nsteps = int(max(k[-1] for k in k_sec))
    k_lyap0 = n_transient * spp
    if lyapunov:
        models = models + models
        init = np.concatenate([init, init])
    datas = [mujoco.MjData(models[0]) for _ in range(nthread)]
    nstate = init.shape[1]
    out_full = np.empty((nb, n_periods + 1, nstate))
    state = init.copy()
    prev = state.copy()
    max_z = np.full(nb, -np.inf)
    min_n = np.full(nb, np.inf)
    first_off = np.full(nb, -1)
    n_adr = models[0].sensor(FLOOR_NORMAL_SENSOR).adr[0]
    log_sum = np.zeros(nb)
    k_twin0 = np.full(nb, -1)
    k_twin_last = np.full(nb, -1)
    # what a twin's pull-back scales: the whole state but the time and the base's x
    full_axes = np.array([i for i in range(QPOS, nstate) if i != QPOS + Robot.QPOS_X], dtype=np.int64)
    done = 0
    while done < nsteps:
        n = min(chunk_steps, nsteps - done)
        # midpoint sampling, as simulate_mujoco
        ctrl = np.stack([c.excitation.controls(step_times(done, n, dt), c.physical) for c, dt in zip(cases, dts)])
        if lyapunov:
            ctrl = np.concatenate([ctrl, ctrl])
        with capture_mujoco_warnings() as caught:
            traj, sensors = pool.rollout(models, datas, state, ctrl)
        full = np.concatenate([prev[:, None, :], traj], axis=1)  # steps done .. done + n
        if caught:
            raise divergence(full, cases, caught)
        for b in range(nb):
            sel = np.nonzero((k_sec[b] >= done) & (k_sec[b] <= done + n))[0]
            out_full[b, sel] = full[b, k_sec[b][sel] - done]
            max_z[b] = max(max_z[b], float(np.max(full[b, :, QPOS + Robot.QPOS_Z])))
            min_n[b] = min(min_n[b], float(np.min(sensors[b, :, n_adr])))
            off = (sensors[b, :, n_adr] <= 0) | (traj[b, :, QPOS + Robot.QPOS_Z] > 0)
            if first_off[b] < 0 and off.any():
                first_off[b] = done + 1 + int(np.argmax(off))
        state = traj[:, -1, :].copy()
        prev = state.copy()
        done += n
        if lyapunov:
            for b in range(nb):
                ref, twin = state[b], state[nb + b]
                if done < k_lyap0[b]:
                    twin[:] = ref
                    continue
                nd = cases[b].physical.nondimensional()
                if k_twin0[b] < 0:
                    k_twin0[b] = done
                    twin[QPOS + Robot.QPOS_THETA] += B.LYAPUNOV_D0 / math.sqrt(2)
                    twin[QVEL + Robot.QVEL_THETA] += nd.rate_to_si(B.LYAPUNOV_D0 / math.sqrt(2))
                elif done <= k_sec[b][-1]:
                    # Benettin's step (`benettin`): measured in the section coordinates, the
                    # whole MuJoCo state pulled back, the base's x set to the reference's
                    d = B.separation(
                        to_section(ref, cases[b].physical), to_section(twin, cases[b].physical), B.SECTION_AXES
                    )
                    log_sum[b] += math.log(d / B.LYAPUNOV_D0)
                    k_twin_last[b] = done
                    B.pull_back(ref, twin, B.LYAPUNOV_D0 / d, full_axes)
            prev = state.copy()
    sections = np.stack([to_section(out_full[b], cases[b].physical) for b in range(nb)])
    lyap = np.full(nb, np.nan)
    measured = k_twin_last > k_twin0  # (both -1 where the twin never started)
    if lyapunov and measured.any():
        span = np.array(
            [
                c.physical.nondimensional().time_to_tau((k_twin_last[b] - k_twin0[b]) * dts[b])
                for b, c in enumerate(cases)
            ]
        )  # [tau]
        lyap[measured] = log_sum[measured] / span[measured]
    # Off the floor: the contact carried nothing at some step (where the exact model's N < 0)
    # or the skid rose above the floor.
    return GroupRun(sections, lyap, (min_n <= 0) | (max_z > 0), out_full[:, -1], min_n[:nb], first_off)
