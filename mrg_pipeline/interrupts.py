"""Ctrl-C that a C extension cannot swallow.

Python runs its SIGINT handler between bytecodes, and a C extension may be running Python code
at that moment: pybind11 converting an argument (SAPIEN's ``component.inertia = [...]`` while
kitchen-demo's 459 beads are built, 0.3 s into an episode) catches the ``KeyboardInterrupt``
the handler raises and reports ``TypeError: incompatible function arguments`` instead, so a
clean Ctrl-C surfaced as a crash and the episode file said ``failed``. :func:`recorded` puts in
a handler that first records the signal, then raises ``KeyboardInterrupt`` as Python's own
does; :func:`received` tells whoever sees the resulting exception (the episode writer, the
command) that it is an interrupt, whatever its type, and :func:`raised` turns such an exception
back into ``KeyboardInterrupt`` (mrg-run, and each mrg-bench worker).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

_received = False


def _handler(signum: int, frame: FrameType | None) -> None:
    global _received
    _received = True
    raise KeyboardInterrupt


@contextmanager
def recorded() -> Iterator[None]:
    """Within the block, SIGINT is recorded before ``KeyboardInterrupt`` is raised; after it the
    previous handler is back and nothing is recorded. Outside the main thread (where no signal
    handler can be set, and none runs) the block changes nothing."""
    global _received
    _received = False
    if threading.current_thread() is not threading.main_thread():  # signals reach the main thread only
        yield
        return
    previous = signal.signal(signal.SIGINT, _handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _received = False


def received() -> bool:
    """Whether SIGINT arrived inside the current :func:`recorded` block (False outside one)."""
    return _received


@contextmanager
def raised() -> Iterator[None]:
    """:func:`recorded`, and an exception that leaves the block after a recorded SIGINT leaves
    it as ``KeyboardInterrupt`` (chained to the exception it replaces)."""
    with recorded():
        try:
            yield
        except Exception as err:
            if _received:
                raise KeyboardInterrupt from err
            raise
