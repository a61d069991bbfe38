"""A Ctrl-C is recorded before it is raised, so an extension that turns it into another error
cannot hide it; the previous SIGINT handler comes back after the block."""

from __future__ import annotations

import os
import signal

import pytest

from mrg_pipeline import interrupts
from swallowed_ctrl_c import swallow_a_ctrl_c


def test_a_swallowed_ctrl_c_is_still_known():
    before = signal.getsignal(signal.SIGINT)
    with interrupts.recorded():
        assert not interrupts.received()
        with pytest.raises(TypeError):
            swallow_a_ctrl_c()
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


def test_raised_turns_a_swallowed_ctrl_c_back_into_a_keyboard_interrupt():
    with pytest.raises(KeyboardInterrupt) as info:
        with interrupts.raised():
            swallow_a_ctrl_c()
    assert isinstance(info.value.__cause__, TypeError)


def test_raised_lets_other_errors_through():
    with pytest.raises(ValueError):
        with interrupts.raised():
            raise ValueError("not an interrupt")


def test_outside_the_main_thread_the_block_changes_nothing():
    import threading

    before = signal.getsignal(signal.SIGINT)
    seen: list[object] = []

    def body() -> None:
        with interrupts.recorded():
            seen.append(signal.getsignal(signal.SIGINT))
            seen.append(interrupts.received())

    t = threading.Thread(target=body)
    t.start()
    t.join()
    assert seen == [before, False]
