"""How every command ends: exit statuses, one-line errors and warnings, progress lines, Ctrl-C
and SIGTERM, run_main."""

from __future__ import annotations

import _thread
import contextlib
import functools
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

from ..folders import _interrupts, _no_interrupt, _release_all, _written
from ..provenance import command_name

__all__ = [
    "run_main",
    "command",
    "warn",
    "progress_bar",
    "step_progress",
    "interrupted_resumable",
    "EXIT_USAGE",
    "EXIT_INTERRUPTED",
    "EXIT_PIPE",
]


#: Exit status of a refused input (argparse's), of a run ended by Ctrl-C (128 + SIGINT) or
#: SIGTERM, and of a run whose reader closed the pipe (128 + SIGPIPE, as the shell reports it).
EXIT_USAGE, EXIT_INTERRUPTED, EXIT_PIPE = 2, 130, 141


def _one_line(text) -> str:
    return " ".join(str(text).split())


def warn(prog: str, message: str) -> None:
    """Print `prog: warning: message` as one line on stderr (`prog` as the command was
    started: `pd_mujoco.provenance.command_name`)."""
    print(f"{command_name(prog)}: warning: {_one_line(message)}", file=sys.stderr, flush=True)


def progress_bar(*, quiet: bool = False, **kw: Any) -> Any:
    """A tqdm progress bar on stderr (keywords: tqdm's), with its rate and estimate of the
    time left; it draws nothing (updates cost nothing) with `quiet` (a command's --quiet)
    or when stderr is not a terminal (a log file or a pipe gets no redraws)."""
    from tqdm import tqdm

    return tqdm(file=sys.stderr, disable=quiet or not sys.stderr.isatty(), **kw)


def step_progress(bar: Any) -> Callable[[int, int], None]:
    """An `on_step(i, n)` (`pd_mujoco.control.run_cycles`'s) that moves `bar` to step i of n."""

    def on_step(i: int, n: int) -> None:
        if i > bar.n:
            bar.total = n
            bar.update(i - bar.n)

    return on_step


def interrupted_resumable(prog: str, out: object, *, replaced: bool, new: str, kept: str) -> int:
    """Say on stderr how Ctrl-C left the output `out` of a run that --resume continues, and
    return `EXIT_INTERRUPTED`: as it was where the run replaced it (--force: the `new` one was
    computed aside and is dropped), else with its `kept` written, to continue with --resume."""
    if replaced:
        line = f"interrupted; {out} is left as it was (the new {new} was not kept)"
    else:
        line = f"interrupted; the {kept} written are kept: continue with the same command and --resume"
    print(f"{prog}: {line}", file=sys.stderr, flush=True)
    return EXIT_INTERRUPTED


def _interrupted_line(prog: str) -> str:
    if not _written:
        return f"{prog}: interrupted; nothing written"
    return f"{prog}: interrupted; kept {', '.join(_written)} (complete); nothing else written"


def run_main(prog: str, main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """Run a script's `main(argv) -> int` and return its exit status (see the module docstring).

    Whatever happens, claimed folders are released and half-written ones removed first.
    SIGTERM is taken like Ctrl-C. An error raised after an interrupt arrived (e.g. ffmpeg,
    which got the same Ctrl-C from the terminal, closed its pipe) counts as the interrupt.
    A reader that closed stdout early (`... | head -1`) ends the run quietly. Messages name
    the command as it was started (`pd_mujoco.provenance.command_name`: "pd-run-cycle" for
    the installed command, `prog` for the script).
    """
    prog = command_name(prog)
    del _written[:]
    _interrupts[:] = []
    restore = _catch_interrupts()
    try:
        try:
            status = main(argv)
        finally:
            with _no_interrupt():
                _release_all()
        if _interrupts and status != EXIT_INTERRUPTED:  # swallowed (raised in a finalizer: "Exception ignored")
            return _interrupted(prog)
        return status
    except KeyboardInterrupt:
        return _interrupted(prog)
    except BrokenPipeError:
        with contextlib.suppress(OSError):  # no second error when Python flushes stdout at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PIPE
    except (ValueError, OSError, RuntimeError) as err:
        if _interrupts:
            return _interrupted(prog)
        if isinstance(err, RuntimeError):
            raise
        print(f"{prog}: error: {_one_line(err)}", file=sys.stderr, flush=True)
        return EXIT_USAGE if isinstance(err, ValueError) else 1
    finally:
        restore()
        _interrupts.clear()


def command(prog: str) -> Callable[[Callable[[list[str] | None], int]], Callable[..., int]]:
    """Decorator of a command's `main(argv) -> int`: the decorated `main(argv=None)` runs it
    through `run_main(prog, ...)`, so the installed command (`pd-...`, which calls
    `pd_mujoco.cli.<name>:main`), scripts/<name>.py and a caller in Python all end through
    the same door. The undecorated function is `main.__wrapped__`."""

    def wrap(fn):
        @functools.wraps(fn)
        def main(argv=None) -> int:
            return run_main(prog, fn, argv)

        return main

    return wrap


#: How long after a swallowed interrupt it is sent again [s].
_RESEND_S = 0.05


def _catch_interrupts():
    """SIGINT and SIGTERM raise KeyboardInterrupt (and are noted), again if the first one was
    swallowed by a finalizer; returns the undo. A SIGINT that was ignored when the process
    started (a background job) stays ignored.

    A KeyboardInterrupt raised in a finalizer or a gc callback (Dask's GC diagnosis runs
    one) is ignored by Python ("Exception ignored in ..."); the unraisable hook
    (`redeliver`) then says nothing and has another thread deliver the signal to the main
    thread's handler again `_RESEND_S` later (`_thread.interrupt_main`: no signal the system
    could still hold for the process when it exits). The resend must not land in the hook
    itself (under load the hook can take longer than that): the thread is started without
    waiting for it, and a signal that lands while `redeliver` is on the stack is sent again
    in turn rather than raised there. Once the run is over no resend is sent, and one
    already sent is taken before the handlers are given back."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    lock, state = threading.Lock(), {"over": False}

    def resend_later(signum: int) -> None:
        def resend() -> None:
            time.sleep(_RESEND_S)
            with lock:
                if not state["over"]:
                    _thread.interrupt_main(signal.Signals(signum))  # the main thread's handler, as if it came again

        _thread.start_new_thread(resend, ())  # no wait for the thread to start (threading's does)

    def handler(signum, frame):
        _interrupts.append(signum)
        while frame is not None:
            if frame.f_code is redeliver.__code__:  # inside the hook: it would be lost there
                resend_later(signum)
                return
            frame = frame.f_back
        raise KeyboardInterrupt

    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, handler)
    previous_hook = sys.unraisablehook

    def redeliver(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and _interrupts:
            resend_later(_interrupts[-1])
            return
        previous_hook(unraisable)

    sys.unraisablehook = redeliver

    def restore():
        # a resend would land after the run (in the interpreter's shutdown: "Exception
        # ignored in threading._shutdown"); one sent just before is taken here, as noted
        while True:
            try:
                with lock:
                    state["over"] = True
                _take_pending_signals()
                break
            except KeyboardInterrupt:  # the resend sent before the lock was taken
                continue
        for sig, h in previous.items():
            signal.signal(sig, h)
        sys.unraisablehook = previous_hook

    return restore


def _take_pending_signals() -> None:
    """A call: Python runs the handlers of signals that arrived before it."""


def _interrupted(prog: str) -> int:
    print(_interrupted_line(prog), file=sys.stderr, flush=True)
    return EXIT_INTERRUPTED
