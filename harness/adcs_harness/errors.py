"""Exit codes of the ``adcs`` command and the errors that map to them.

Every foreseeable harness error is an :class:`AdcsError`: ``adcs`` prints it as one line
(``adcs <command>: error: <message>``; with ``--debug`` also the traceback) and exits with its code. The codes
are the same for every command, so scripts and CI can tell "the run missed its requirement" from "the run
could not be trusted" from "the command was wrong".
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Any, Callable, Iterator

EXIT_OK = 0  #: completed, and the requirement is met / the check passes
EXIT_CHECK_FAILED = 1  #: completed, and the requirement is missed or the check fails (compare, replay, mc rate)
EXIT_USAGE = 2  #: bad input: an option, a scenario, a file, an output folder in use, a missing build
EXIT_RUN_FAILED = 3  #: the run failed or is incomplete (a node exited non-zero or by a signal, a write failed,
#: cases of a campaign could not run); it has no verdict
EXIT_FOREIGN_TRAFFIC = 4  #: completed, but the link carried another run's messages: the numbers are not evidence
EXIT_INTERRUPTED = 130  #: interrupted (Ctrl-C, SIGTERM): the output is marked incomplete


class AdcsError(Exception):
    """A harness error with a one-line message that names the file or option and says what to do."""

    exit_code: int = EXIT_USAGE


class UsageError(AdcsError, ValueError):
    """Bad input: an option, a scenario or a file the command cannot use."""

    exit_code = EXIT_USAGE


class RunFailed(AdcsError, RuntimeError):
    """A run (or a step of a command) started but could not complete; its output is marked incomplete."""

    exit_code = EXIT_RUN_FAILED


@contextmanager
def sigterm_raises(make: Callable[[], BaseException]) -> Iterator[None]:
    """Within the block, SIGTERM raises make() in the main thread, as Ctrl-C raises KeyboardInterrupt, so the
    command's cleanup (its processes stopped, its folder marked incomplete) runs; outside the main thread, where
    no signal arrives, nothing changes. The previous handler comes back on the way out."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_term(_signum: int, _frame: Any) -> None:
        raise make()

    old = signal.signal(signal.SIGTERM, on_term)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
