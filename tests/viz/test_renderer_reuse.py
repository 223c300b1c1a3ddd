"""Renderers kept for reuse (`pd_mujoco.viz._gl.lend_renderer`): a kept one draws the very
pixels a fresh one does, whatever it drew before; at most `KEEP_IDLE` stay idle and the
rest are closed; two alive at once never share one; a forked child forgets its parent's."""

import os
import threading

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation
from pd_mujoco.viz import _gl
from pd_mujoco.viz.render import TrajectoryRenderer

W, H = 96, 64


@pytest.fixture(scope="module")
def run():
    params = Params.paper()
    return simulate_mujoco(RunSetup(params, duration=1.0), inputs=lambda t: Excitation().inputs(t, params))


@pytest.fixture(autouse=True)
def no_idle():
    _gl.close_idle()
    yield
    _gl.close_idle()


def test_a_kept_renderer_draws_what_a_fresh_one_does(run):
    times = [0.0, 0.4, 0.9]
    with TrajectoryRenderer(run, width=W, height=H) as fresh:
        first = fresh._renderer
        expected = [fresh.frame(t) for t in times]
    with TrajectoryRenderer(run, width=W, height=H, shadows=False) as other:  # other flags between
        other.segmentation(0.5)
        other.frame(0.7)
    with TrajectoryRenderer(run, width=W, height=H) as kept:
        assert kept._renderer is first  # reused, not made again
        got = [kept.frame(t) for t in reversed(times)][::-1]
    for e, g in zip(expected, got):
        np.testing.assert_array_equal(g, e)


def test_at_most_keep_idle_stay_idle_and_the_rest_are_closed(run):
    sizes = [(W + 2 * k, H) for k in range(_gl.KEEP_IDLE + 1)]
    views = [TrajectoryRenderer(run, width=w, height=h) for w, h in sizes]
    renderers = [v._renderer for v in views]
    for v in views:
        v.close()
    assert len(_gl._idle) == _gl.KEEP_IDLE
    assert renderers[0]._mjr_context is None  # the least recently kept: closed
    assert all(r._mjr_context is not None for r in renderers[1:])


def test_two_alive_at_once_get_their_own_and_one_is_kept(run):
    a, b = TrajectoryRenderer(run, width=W, height=H), TrajectoryRenderer(run, width=W, height=H)
    assert a._renderer is not b._renderer
    ra, rb = a._renderer, b._renderer
    a.close(), b.close()
    assert len(_gl._idle) == 1
    assert ra._mjr_context is not None and rb._mjr_context is None  # the second of one key: closed


def test_a_forked_child_forgets_the_parents(run):
    TrajectoryRenderer(run, width=W, height=H).close()
    assert _gl._idle
    pid = os.fork()
    if pid == 0:  # the child: its inherited contexts must not be lent
        os._exit(0 if not _gl._idle else 1)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert _gl._idle  # the parent's are still kept


def test_a_renderer_kept_in_one_thread_draws_in_another(run):
    with TrajectoryRenderer(run, width=W, height=H) as r:
        first, expected = r._renderer, r.frame(0.6)
    got = {}

    def draw():
        with TrajectoryRenderer(run, width=W, height=H) as other:
            got["same"], got["image"] = other._renderer is first, other.frame(0.6)

    worker = threading.Thread(target=draw)
    worker.start()
    worker.join()
    assert got["same"] == (os.environ.get("MUJOCO_GL") == "egl")  # other backends stay with their thread
    np.testing.assert_array_equal(got["image"], expected)
    with TrajectoryRenderer(run, width=W, height=H) as again:  # and back in this thread
        np.testing.assert_array_equal(again.frame(0.6), expected)
