"""The launcher's handling of signals sent to it (no processes are started here)."""

from __future__ import annotations

import os
import signal

import pytest

from syncpath.launch.launcher import _terminate_as_interrupt


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_end_a_launch_as_ctrl_c_does(sig):
    """The DDS launcher's children run in sessions of their own: a SIGTERM (kill, an
    expiring timeout) or a SIGHUP to the launcher must take the Ctrl-C path that stops
    them (they were left running to the horizon as orphans). Inside the context both
    signals raise KeyboardInterrupt; the previous handlers are back after it."""
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    with pytest.raises(KeyboardInterrupt), _terminate_as_interrupt():
        os.kill(os.getpid(), sig)  # the handler runs as soon as kill returns
    assert {s: signal.getsignal(s) for s in before} == before
