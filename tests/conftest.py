"""Import the package before any test module imports mujoco, so that MUJOCO_GL is settled
(pd_mujoco.viz._gl) before mujoco reads it; otherwise mujoco falls back to GLFW, which warns
without a display. (That order is tested on its own, in a subprocess, in test_render.py.)"""

import os
import signal
import threading

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")  # the library sets no backend
import pd_mujoco  # noqa: E402, F401

_STOPS = (signal.SIGINT, signal.SIGTERM)


@pytest.fixture(autouse=True)
def _signal_handlers_given_back():
    """Each test leaves Ctrl-C's and SIGTERM's handlers as it found them: a run that ignores
    them for a moment (a cleanup, a cluster's start) and fails to give them back would make
    every later test in the worker, and every process it starts, deaf to interrupts. The
    handlers are restored and the test that changed them fails."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {s: signal.getsignal(s) for s in _STOPS}
    yield
    changed = {s: signal.getsignal(s) for s in _STOPS if signal.getsignal(s) != before[s]}
    for s in changed:
        signal.signal(s, before[s])
    assert not changed, f"the test left these signal handlers changed: {changed}"
