"""The interpreter is released while Rust flies: another Python thread makes progress *during*
a long run or a large vector step. With the interpreter held it could not run a single
bytecode inside the call, so progress strictly inside the call's window is the proof."""

import threading
import time

import numpy as np

import neuroquad


def ticks_during(call):
    """Run `call` while a thread records the time of each of its loop iterations; return the
    number of iterations strictly inside the middle 80 % of the call, and the call's length."""
    stamps = []
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            stamps.append(time.perf_counter())

    t = threading.Thread(target=spin)
    t.start()
    time.sleep(0.05)
    t0 = time.perf_counter()
    call()
    t1 = time.perf_counter()
    stop.set()
    t.join()
    lo, hi = t0 + 0.1 * (t1 - t0), t1 - 0.1 * (t1 - t0)
    return sum(lo < s < hi for s in stamps), t1 - t0


def test_a_long_run_releases_the_interpreter():
    inside, length = ticks_during(lambda: neuroquad.run("rossler", controller="se3", set={"duration_s": 600, "events[0].t_s": 200, "events[1].t_s": 400}))
    assert length > 0.05
    assert inside > 100, (inside, length)


def test_a_vector_step_releases_the_interpreter():
    v = neuroquad.VecEnv("circle_wind", 20000)
    v.reset(seed=1)
    actions = np.zeros((20000, 4), np.float32)

    inside, length = ticks_during(lambda: v.step(actions))
    assert inside > 100, (inside, length)
