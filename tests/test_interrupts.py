"""A Ctrl-C is recorded before it is raised, so an extension that turns it into another error
cannot hide it; the previous SIGINT handler comes back after the block."""

from __future__ import annotations

import os
import signal

import pytest

from mrg_pipeline import interrupts


def _swallowing_extension() -> None:
    """What pybind11 does when SIGINT lands while it converts an argument."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):  # the handler runs between bytecodes
            pass
    except KeyboardInterrupt:
        raise TypeError("incompatible function arguments") from None


def test_a_swallowed_ctrl_c_is_still_known():
    before = signal.getsignal(signal.SIGINT)
    with interrupts.recorded():
        assert not interrupts.received()
        with pytest.raises(TypeError):
            _swallowing_extension()
        assert interrupts.received()
    assert not interrupts.received()  # outside a block nothing is recorded
    assert signal.getsignal(signal.SIGINT) is before


def test_a_plain_ctrl_c_is_still_a_keyboard_interrupt():
    with interrupts.recorded():
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):
                pass
        assert interrupts.received()
