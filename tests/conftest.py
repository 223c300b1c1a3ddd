"""Import the package before any test module imports mujoco, so that MUJOCO_GL is settled
(pd_mujoco.viz._gl) before mujoco reads it; otherwise mujoco falls back to GLFW, which warns
without a display. (That order is tested on its own, in a subprocess, in test_render.py.)"""

import os
import signal
import threading

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")  # the library sets no backend
import pd_mujoco  # noqa: E402, F401

#: Ctrl-C's and SIGTERM's handlers as a test process starts (Python's defaults).
_BASELINE = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}


@pytest.fixture(autouse=True)
def _signal_handlers_given_back():
    """Each test starts with Ctrl-C's and SIGTERM's default handlers and must leave them so:
    a run that ignores them for a moment (a cleanup, a cluster's start) and fails to give
    them back would make every later test in the worker, and every process it starts, deaf
    to interrupts. The defaults are put back after each test, and a test that changed them
    fails."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    for s, handler in _BASELINE.items():
        signal.signal(s, handler)
    yield
    changed = {s: signal.getsignal(s) for s, handler in _BASELINE.items() if signal.getsignal(s) != handler}
    for s in changed:
        signal.signal(s, _BASELINE[s])
    assert not changed, f"the test left these signal handlers changed: {changed}"


def pytest_collection_modifyitems(config, items):
    """The long end-to-end runs (`@pytest.mark.slow`, the docs pages' commands among them)
    first, in their order, then the rest: under `-n 2` the workers start on the long ones and
    the short tests fill in around them (longest first), instead of two long ones left to
    run side by side at the end while nothing else remains."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
