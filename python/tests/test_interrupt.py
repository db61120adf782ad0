"""Ctrl-C stops every long call within 0.5 s (KeyboardInterrupt), keeping nothing unfinished:
`run`, `sweep` and `compare` with the built-in controllers (flown detached from the
interpreter) and `run` with a Python controller. SIGINT is sent by a timer thread, as a
terminal's Ctrl-C is delivered to the process."""

import os
import signal
import threading
import time

import pytest

import neuroquad

# Long enough that no call finishes before the signal: 10^6 control steps take seconds.
LONG = {"duration_s": 20000.0}
DELAY_S = 0.3
# Hover thrust holds this vehicle on its point for the whole flight (no wind, no drag).
HOVER = """name = "hover"
duration_s = 20000.0
[trajectory.path]
kind = "hover"
position_m = [0.0, 0.0, 1.0]
"""
WITHIN_S = 0.5


def interrupted(call):
    """Send SIGINT DELAY_S after starting `call`; the seconds from the signal to the
    KeyboardInterrupt. Python's own handler is installed for the call: a process started in the
    background of a non-interactive shell inherits SIGINT ignored, and Python then installs none."""
    sent = []
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)

    def fire():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(DELAY_S, fire)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
        return time.monotonic() - sent[0]
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals reach the main thread")
@pytest.mark.parametrize(
    "call",
    [
        pytest.param(lambda _: neuroquad.run("circle_wind", set=LONG), id="run"),
        pytest.param(lambda _: neuroquad.run("circle_wind", controller="se3", set=LONG), id="run-se3"),
        pytest.param(lambda _: neuroquad.sweep("circle_wind", 64, controllers=["se3"], set=LONG), id="sweep"),
        pytest.param(lambda d: neuroquad.sweep("circle_wind", 64, controllers=["se3"], set=LONG, out=d / "s"), id="sweep-out"),
        pytest.param(lambda _: neuroquad.compare(["circle_wind"], ["se3", "neural-smc"], set=LONG), id="compare"),
        pytest.param(
            lambda _: neuroquad.run(HOVER, controller=lambda obs: [3.5] * 4),
            id="run-python-controller",
        ),
    ],
)
def test_ctrl_c_interrupts_within_half_a_second(call, tmp_path):
    took = interrupted(lambda: call(tmp_path))
    assert took < WITHIN_S, f"KeyboardInterrupt {took:.3f} s after SIGINT"
    # Nothing unfinished is left: no folder (a sweep's journal of finished rows is hidden).
    assert [p.name for p in tmp_path.iterdir() if not p.name.startswith(".")] == []

