"""MuJoCo's step called from numba (`engines.mujoco.compiled_loop`): `step_start` +
`step_finish` take MuJoCo's own `mj_step`, bit for bit, on every integrator; the struct
views read and write the data's own time and warning counters."""

import mujoco
import numpy as np
import pytest
from numba import njit

from pd_mujoco import Params
from pd_mujoco.engines.mujoco.compiled_loop import field_views, step_finish, step_start
from pd_mujoco.engines.mujoco.model import ContactSettings, Robot, build_model


@njit
def _steps(m, d, integrator, n, ctrl):
    for i in range(n):
        ctrl[0] = 0.05 * np.sin(1e-2 * i)
        step_start(m, d, integrator)
        step_finish(m, d, integrator)


@pytest.mark.parametrize("integrator", ["RK4", "Euler", "implicit", "implicitfast", "discrete"])
def test_split_step_is_mj_step(integrator):
    model = build_model(Params.paper(), contact=ContactSettings(integrator=integrator))
    a, b = Robot(model), Robot(model)
    a.reset(theta=-1.0, theta_dot=2.0)
    b.reset(theta=-1.0, theta_dot=2.0)
    n = 400
    _steps(model._address, a.data._address, int(model.opt.integrator), n, a.data.ctrl)
    for i in range(n):
        b.data.ctrl[0] = 0.05 * np.sin(1e-2 * i)
        mujoco.mj_step(model, b.data)
    assert a.data.time == b.data.time
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_array_equal(a.data.qvel, b.data.qvel)


def test_field_views_are_the_datas_fields():
    model = build_model(Params.paper())
    data = mujoco.MjData(model)
    time, warning = field_views(data)
    data.time = 1.25
    assert time[0] == 1.25
    time[0] = 2.5
    assert data.time == 2.5
    assert warning.size == 2 * len(data.warning)
    data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 3
    assert warning[2 * int(mujoco.mjtWarning.mjWARN_BADQACC) + 1] == 3
