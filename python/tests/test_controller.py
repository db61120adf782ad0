"""Python controllers fly on the same plant as the built-in ones."""

import json

import numpy as np
import pytest

import neuroquad
from se3_port import Se3Port

# The 22 documented columns minus time and the reference (identical by construction).
STATE_AND_THRUSTS = list(neuroquad.STATE_NAMES) + ["T1", "T2", "T3", "T4"]


def port_for(scenario, settings):
    builtin = neuroquad.run(scenario, controller="se3", set=settings)
    params = neuroquad.Sim(scenario, set=settings).params
    return builtin, Se3Port(params, builtin.summary["params"])


@pytest.mark.parametrize("scenario, settings", [("circle_wind", {}), ("rossler", {"duration_s": 120, "events[0].t_s": 60, "events[1].t_s": 90})])
def test_a_python_port_of_se3_gives_se3s_numbers(scenario, settings):
    builtin, port = port_for(scenario, settings)
    mine = neuroquad.run(scenario, controller=port, set=settings)
    assert mine.completed and mine.summary["controller"] == "se3-python"
    worst = 0.0
    for name in STATE_AND_THRUSTS:
        a, b = mine.timeseries[name], builtin.timeseries[name]
        worst = max(worst, float(np.max(np.abs(a - b))))
    # The only difference is the platform's sin/cos/hypot against Rust's libm (an ulp now and
    # then), which the stable closed loop does not amplify: largest difference of any state
    # component or thrust measured 2.7e-15 on circle_wind (6000 steps), 4.3e-14 on 120 s of
    # rossler (payload steps moved to 60 s and 90 s), 4.1e-13 on the whole 1600 s rossler
    # (units: rad, rad/s, m, m/s, N).
    assert worst < 1e-12, worst
    for key in ("pos_rmse_m", "pos_max_err_m", "yaw_rmse_deg", "max_tilt_deg", "thrust_max_n", "thrust_min_n"):
        assert mine.summary[key] == pytest.approx(builtin.summary[key], rel=1e-12, abs=1e-15), key


def test_stepping_by_hand_equals_the_run():
    _, port = port_for("circle_wind", {"duration_s": 20})
    run = neuroquad.run("circle_wind", controller=port, set={"duration_s": 20})
    sim = neuroquad.Sim("circle_wind", set={"duration_s": 20})
    obs = sim.reset()
    port.reset()
    xs = []
    while sim.running:
        xs.append(sim.true_state[6])
        obs = sim.step(port.step(obs))
    np.testing.assert_array_equal(np.array(xs), run.timeseries["x"])


def test_an_exception_stops_the_run_and_keeps_the_partial_result():
    class Flaky:
        name = "flaky"

        def __init__(self):
            self.resets = 0

        def reset(self):
            self.resets += 1

        def step(self, obs):
            if obs.k == 120:
                raise ZeroDivisionError("the law divided by zero")
            return [3.6, 3.6, 3.5, 3.5]

    c = Flaky()
    with pytest.raises(ZeroDivisionError, match="divided by zero") as info:
        neuroquad.run("circle_wind", controller=c)
    assert c.resets == 1
    partial = info.value.result
    assert partial.summary["steps"] == 120 and not partial.completed
    assert "ZeroDivisionError" in partial.error and "t = 2.400 s" in partial.error
    assert partial.timeseries["t"].shape == (120,)
    # A controller that returns nonsense is stopped the same way.
    with pytest.raises(ValueError, match="four thrusts") as info:
        neuroquad.run("circle_wind", controller=lambda obs: [1.0, 2.0])
    assert info.value.result.summary["steps"] == 0


def test_a_callable_flies_and_the_controller_sees_the_window():
    seen = []

    def hover_on_reference(obs):
        seen.append((obs.k, obs.t, obs.reference.shape, obs.state.shape, obs.applied.copy()))
        return np.full(4, 3.5)

    r = neuroquad.run("circle_wind", controller=hover_on_reference, set={"duration_s": 11, "settle_s": 1})
    assert r.controller == "hover_on_reference"
    assert seen[0][:4] == (0, 0.0, (3, 11), (12,))
    assert seen[5][1] == pytest.approx(0.1)
    np.testing.assert_array_equal(seen[1][4], [3.5] * 4)


def test_a_python_controller_takes_part_in_compare(tmp_path, cli):
    _, port = port_for("circle_wind", {"duration_s": 30})
    out = neuroquad.compare(["circle_wind"], ["se3", port], set={"duration_s": 30}, out=tmp_path / "py")
    names = [s["controller"] for s in out.summaries]
    assert names == ["se3", "se3-python"]
    assert "| circle_wind | se3-python | yes |" in out.markdown
    assert (tmp_path / "py" / "circle_wind" / "se3-python" / "timeseries.csv").exists()
    a, b = out.summaries
    assert b["pos_rmse_m"] == pytest.approx(a["pos_rmse_m"], rel=1e-12)
    # The built-in pairs are the CLI's, byte for byte.
    cli("compare", "circle_wind", "--controller", "se3", "--set", "duration_s=30", "--out", tmp_path / "cli")
    name = "circle_wind/se3/timeseries.csv"
    assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    cli_rows = (tmp_path / "cli" / "comparison.csv").read_text().splitlines()
    py_rows = (tmp_path / "py" / "comparison.csv").read_text().splitlines()
    assert py_rows[:2] == cli_rows[:2]
    with pytest.raises(ValueError, match="given twice"):
        neuroquad.compare(["circle_wind"], [port, port])
    summary = json.loads((tmp_path / "py" / "circle_wind" / "se3-python" / "summary.json").read_text())
    assert summary["controller"] == "se3-python"
