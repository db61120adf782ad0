"""A seeded fuzz of the Python front end: valid calls of every public function and class
(`run`, `compare`, `sweep`, `Sim`, `Env`, `VecEnv`, their `reset` and `step`) with one argument
replaced by a hostile value (wrong types, negative and huge ints, NaN, infinities, complex
numbers, odd strings, arrays of the wrong shape or dtype, callables that raise). The cases run
in a child interpreter (warnings raised as errors: a silent conversion is a finding), each
under a time limit, so an abort (a failed allocation, a panic
across the boundary) or a hang is seen, not suffered. Every case must return or raise one of
the documented exceptions (ValueError, including ScenarioError; TypeError; EpisodeEnded; the
user's own exception from a Python controller); a ValueError or TypeError must name the
argument that was replaced (its name, or for `set` the dotted key, for `scenario` the
scenario). The counts are printed (`pytest -s`)."""

import json
import math
import os
import queue
import subprocess
import sys
import threading

SEED = 17
CASES = 1500
CASE_LIMIT_S = 60.0

SHORT = {"duration_s": 11.0}


def _values(np):
    """The hostile values every argument is tried with."""
    nan, inf = math.nan, math.inf
    return [
        None, True, 0, 1, -1, 3, 2**31, 2**63, 2**64 - 2, 2**64, -(2**64), 10**9, 10**12, 2**200,
        0.5, -0.0, nan, inf, -inf, 1e308, 1j, "x", "", "circle_wind", "../../victim", "-dash",
        "a" * 5000, "\udcff", "x = 1", "name = 'a'\nduration_s = nan", b"bytes", [], [1, 2, 3],
        [nan] * 4, [0.0] * 4, (0.1, 0.2, 0.3), (nan, 1.0, 1.0), [2**200] * 3, {}, {"a": 1},
        {"plant.cd": nan}, {"duration_s": -1}, {"position": -1.0}, ["plant.cd=0.1"], ["plant.cd"],
        object(), np.zeros(4), np.zeros((2, 4)), np.full(4, nan), np.zeros(4, complex) + 1j,
        np.array(["a"] * 4), np.zeros(4, object), np.zeros(0), np.int64(5), np.float32(0.5),
        np.uint64(2**63), "0..1", "plant.cd=0.01..0.1", "1/2", "2/1", "0/0",
    ]


class UserError(Exception):
    """What the fuzz's own Python controllers raise."""


def _child(seed, cases):
    import random

    import numpy as np

    import neuroquad as nq

    # A warning is a silent conversion (NumPy dropping an imaginary part): a finding too.
    import warnings

    warnings.simplefilter("error")
    rng = random.Random(seed)
    values = _values(np)

    def hover(obs):
        return [3.5] * 4

    def raising(obs):
        raise UserError("the controller's own error")

    def none(obs):
        return None

    values += [hover, raising, none]

    def env():
        e = nq.Env("circle_wind", max_steps=20)
        e.reset(1)
        return e

    def vec():
        v = nq.VecEnv("circle_wind", 2, max_steps=20)
        v.reset(seed=1)
        return v

    def sim():
        s = nq.Sim("circle_wind", set=SHORT)
        s.reset(1)
        return s

    # target: (call(**kwargs), valid keyword arguments)
    targets = {
        "run": (lambda **k: nq.run(**k), {"scenario": "circle_wind", "controller": "se3", "seed": 1, "set": SHORT}),
        "Sim": (lambda **k: nq.Sim(**k), {"scenario": "circle_wind", "seed": 1, "set": SHORT}),
        "Sim.reset": (lambda **k: sim().reset(**k), {"seed": 2}),
        "Sim.step": (lambda **k: sim().step(**k), {"thrusts": [3.5] * 4}),
        "Env": (
            lambda **k: nq.Env(**k).reset(1),
            {"scenario": "circle_wind", "set": SHORT, "action": "rates", "max_rates": [3.0, 3.0, 1.5],
             "rate_gains": [20.0, 20.0, 10.0], "lookahead": 3, "lookahead_stride": 10,
             "reward": {"position": 1.0}, "max_steps": 20},
        ),
        "Env.reset": (lambda **k: env().reset(**k), {"seed": 2}),
        "Env.step": (lambda **k: env().step(**k), {"action": [0.0] * 4}),
        "VecEnv": (
            lambda **k: nq.VecEnv(**k).reset(seed=1),
            {"scenario": "circle_wind", "num_envs": 2, "set": SHORT, "lookahead": 3,
             "lookahead_stride": 10, "max_steps": 20, "autoreset_mode": "same_step", "threads": 2},
        ),
        "VecEnv.reset": (lambda **k: vec().reset(**k), {"seed": 2}),
        "VecEnv.step": (lambda **k: vec().step(**k), {"actions": np.zeros((2, 4))}),
        "sweep": (
            lambda **k: nq.sweep(**k),
            {"scenario": "circle_wind", "runs": 3, "vary": {"plant.cd": (0.01, 0.1)}, "controllers": ["se3"],
             "set": SHORT, "seed": 1, "shard": "0/1"},
        ),
        "compare": (
            lambda **k: nq.compare(**k),
            {"scenarios": ["circle_wind"], "controllers": ["se3"], "set": SHORT, "summaries_only": True},
        ),
    }
    names = sorted(targets)
    for i in range(cases):
        name = names[rng.randrange(len(names))]
        call, valid = targets[name]
        arg = sorted(valid)[rng.randrange(len(valid))]
        value = values[rng.randrange(len(values))]
        kwargs = dict(valid)
        kwargs[arg] = value
        print(json.dumps({"start": i, "target": name, "arg": arg, "value": repr(value)[:60]}), flush=True)
        outcome, message, key = "ok", "", None
        try:
            call(**kwargs)
        except BaseException as e:  # noqa: BLE001 - every outcome is reported, panics included
            # What the user reads: the message and its notes (PyO3 notes the argument it was
            # converting: "while processing 'reward'").
            message = " | ".join([str(e)[:300], *getattr(e, "__notes__", [])])
            key = getattr(e, "key", None)
            outcome = type(e).__name__
            for kind in (UserError, nq.ScenarioError, nq.EpisodeEnded, ValueError, TypeError):
                if isinstance(e, kind):
                    outcome = kind.__name__
                    break
        print(json.dumps({"end": i, "outcome": outcome, "message": message, "key": key}), flush=True)


# What a ValueError or TypeError about each argument may name besides the argument itself.
ALSO = {
    "scenario": ("scenario", "built-in", "TOML", "toml", "file"),
    "scenarios": ("scenario", "built-in", "TOML", "toml", "file"),
    "set": ("set", "override", "KEY=VALUE"),
    "thrusts": ("thrust",),
    "action": ("action",),
    "actions": ("actions",),
    "controllers": ("controller",),
    "autoreset_mode": ("autoreset",),
}
DOCUMENTED = {"ValueError", "ScenarioError", "TypeError", "EpisodeEnded", "UserError"}


def names_the_argument(arg, value, outcome, message, key):
    if outcome not in ("ValueError", "ScenarioError", "TypeError"):
        return True
    if arg in message or any(t in message for t in ALSO.get(arg, ())):
        return True
    if key is None:
        return False
    # A scenario argument: any key of that scenario; settings: a key the settings wrote.
    return arg in ("scenario", "scenarios") or key in value


def test_hostile_arguments_raise_documented_exceptions_naming_the_argument():
    child = subprocess.Popen(
        [sys.executable, __file__, str(SEED), str(CASES)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines: "queue.Queue[str | None]" = queue.Queue()

    def read():
        for line in child.stdout:
            lines.put(line)
        lines.put(None)

    threading.Thread(target=read, daemon=True).start()
    counts = {"cases": 0, "ok": 0, "aborts": 0, "hangs": 0, "panics": 0, "undocumented": 0, "wrong_key": 0}
    problems = []
    started = None
    while True:
        try:
            line = lines.get(timeout=CASE_LIMIT_S)
        except queue.Empty:
            counts["hangs"] += 1
            problems.append(f"hang: {started}")
            child.kill()
            break
        if line is None:
            break
        rec = json.loads(line)
        if "start" in rec:
            started = rec
            continue
        counts["cases"] += 1
        outcome = rec["outcome"]
        if outcome == "ok":
            counts["ok"] += 1
        elif outcome == "PanicException":
            counts["panics"] += 1
            problems.append(f"panic: {started} {rec}")
        elif outcome not in DOCUMENTED:
            counts["undocumented"] += 1
            problems.append(f"undocumented {outcome}: {started} {rec['message']}")
        if not names_the_argument(started["arg"], started["value"], outcome, rec["message"], rec["key"]):
            counts["wrong_key"] += 1
            problems.append(f"does not name {started['arg']!r}: {started} {rec['message']}")
        started = None
    child.wait(timeout=CASE_LIMIT_S)
    if child.returncode != 0 and counts["hangs"] == 0:
        counts["aborts"] += 1
        problems.append(f"child exited {child.returncode} during {started}: {child.stderr.read()[-2000:]}")
    print(" ".join(f"{k} {v}" for k, v in counts.items()))
    assert problems == [], "\n".join(problems[:20])
    assert counts["cases"] == CASES


if __name__ == "__main__":
    _child(int(sys.argv[1]), int(sys.argv[2]))
