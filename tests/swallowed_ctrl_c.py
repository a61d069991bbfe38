"""A test helper: what pybind11 does when SIGINT lands while it converts an argument (it catches
the ``KeyboardInterrupt`` and raises ``TypeError``), see :mod:`mrg_pipeline.interrupts`."""

from __future__ import annotations

import os
import signal


def swallow_a_ctrl_c() -> None:
    """Send this process SIGINT and report the resulting interrupt as a ``TypeError``."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):  # the handler runs between bytecodes
            pass
    except KeyboardInterrupt:
        raise TypeError("incompatible function arguments") from None
