"""Ctrl-C that a C extension cannot swallow.

Python runs its SIGINT handler between bytecodes, and a C extension may be running Python code
at that moment: pybind11 converting an argument (SAPIEN's ``component.inertia = [...]`` while
kitchen-demo's 459 beads are built, 0.3 s into an episode) catches the ``KeyboardInterrupt``
the handler raises and reports ``TypeError: incompatible function arguments`` instead, so a
clean Ctrl-C surfaced as a crash and the episode file said ``failed``. :func:`recorded` puts in
a handler that first records the signal, then raises ``KeyboardInterrupt`` as Python's own
does; :func:`received` tells whoever sees the resulting exception (the episode writer, the
command) that it is an interrupt, whatever its type.
"""

from __future__ import annotations

import signal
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
    """Within the block, SIGINT is recorded before ``KeyboardInterrupt`` is raised (main thread
    only); after it the previous handler is back and nothing is recorded."""
    global _received
    _received = False
    previous = signal.signal(signal.SIGINT, _handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _received = False


def received() -> bool:
    """Whether SIGINT arrived inside the current :func:`recorded` block (False outside one)."""
    return _received
