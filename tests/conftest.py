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


#: The longest tests, minutes each, longest first (as measured on the 2-core machine): the docs
#: pages' and the README's commands run as typed, and the built site in a browser.
_PAGE = "tests/test_docs.py::test_every_command_line_of_a_page_runs_as_typed"
LONGEST = (
    f"{_PAGE}[studies.md]",
    "tests/test_readme.py::test_every_command_line_runs_as_typed",
    f"{_PAGE}[speed.md]",
    f"{_PAGE}[rendering.md]",
    "tests/test_site.py::test_the_built_site_reads_well_in_a_browser",
    f"{_PAGE}[benchmarks.md]",
    _PAGE,
)


def _place(item) -> tuple[int, bool]:
    """(the item's place in `LONGEST`, or past it; whether it is not `slow`)."""
    rank = next((k for k, prefix in enumerate(LONGEST) if item.nodeid.startswith(prefix)), len(LONGEST))
    return rank, item.get_closest_marker("slow") is None


def pytest_collection_modifyitems(config, items):
    """The longest tests (`LONGEST`, in its order) first, then the other long end-to-end
    runs (`@pytest.mark.slow`), then the rest, each group in its order: xdist hands the first
    tests out round robin, so under `-n 2` the workers start on the long ones, one each, and
    the short tests fill in around them, instead of a long one left to run alone at the end."""
    items.sort(key=_place)
