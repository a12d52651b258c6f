"""Child processes that leave Ctrl-C to their parent: started while SIGINT is ignored, they
keep ignoring it (a signal's ignored disposition survives fork and exec, and Python installs
its KeyboardInterrupt handler only where SIGINT was not ignored at start-up), so one Ctrl-C
in a terminal stops the parent cleanly instead of printing a traceback per worker."""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator


@contextlib.contextmanager
def children_ignore_interrupts() -> Iterator[bool]:
    """Ignore SIGINT in this process while the block starts its child processes.

    The previous handler is back when the block ends (a Ctrl-C during the block is lost:
    keep the block to the start of the children). Off the main thread, where handlers cannot
    be set, the block changes nothing.

    Yields
    ------
    bool
        Whether SIGINT is ignored during the block (False off the main thread).

    Examples
    --------
    >>> import signal
    >>> before = signal.getsignal(signal.SIGINT)
    >>> with children_ignore_interrupts() as ignored:
    ...     signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    True
    >>> signal.getsignal(signal.SIGINT) is before
    True
    """
    if threading.current_thread() is not threading.main_thread():
        yield False
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield True
    finally:
        signal.signal(signal.SIGINT, previous)
