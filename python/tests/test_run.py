"""`neuroquad.run` against the CLI: the same scenario and seed give the same bytes."""

import json

import numpy as np
import pytest

import neuroquad
from conftest import without_wall

TEXT = """
name = "gusty_hover"
duration_s = 30.0
settle_s = 5.0
seed = 4
[plant]
flapping = true
[wind]
mean_speed_m_s = 1.5
[wind.turbulence]
intensity = "moderate"
[trajectory.path]
kind = "hover"
position_m = [0.0, 0.0, 1.5]
"""


@pytest.mark.parametrize(
    "scenario, controller, seed, settings",
    [
        ("circle_wind", "se3", 11, {}),
        # Actuator lag and delay, IMU + mocap, the on-board EKF: more columns, same bytes.
        ("circle_wind_real", "se3", 2, {"duration_s": 30}),
        ("circle_wind", None, 5, {"plant.cd": 0.08, "duration_s": 60}),
        ("rossler", "nominal-smc", None, {"duration_s": 40, "events[0].t_s": 20, "events[1].t_s": 30}),
    ],
)
def test_files_equal_the_cli_bytes(cli, tmp_path, scenario, controller, seed, settings):
    args = ["run", scenario, "--out", tmp_path / "cli", "--no-figures"]
    if controller:
        args += ["--controller", controller]
    if seed is not None:
        args += ["--seed", seed]
    for k, v in settings.items():
        args += ["--set", f"{k}={v}"]
    cli(*args)
    r = neuroquad.run(scenario, controller=controller, seed=seed, set=settings)
    r.write(tmp_path / "py")
    cli_dir = tmp_path / "cli" / scenario
    assert (tmp_path / "py" / "timeseries.csv").read_bytes() == (cli_dir / "timeseries.csv").read_bytes()
    want = json.loads((cli_dir / "summary.json").read_text())
    got = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert without_wall(got) == without_wall(want)
    # The Result's own views are the same record.
    assert without_wall(r.summary) == without_wall(want)
    header = (cli_dir / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert r.columns == header == list(r.timeseries)
    table = np.loadtxt(cli_dir / "timeseries.csv", delimiter=",", skiprows=1)
    for i, name in enumerate(header):
        np.testing.assert_array_equal(r.timeseries[name], table[:, i], err_msg=name)


def test_toml_text_and_files_load_alike(cli, tmp_path):
    path = tmp_path / "gusty_hover.toml"
    path.write_text(TEXT)
    by_text = neuroquad.run(TEXT, controller="se3")
    by_path = neuroquad.run(path, controller="se3")
    by_str = neuroquad.run(str(path), controller="se3")
    for r in (by_path, by_str):
        np.testing.assert_array_equal(r.timeseries["x"], by_text.timeseries["x"])
    by_text.write(tmp_path / "py")
    cli("run", path, "--controller", "se3", "--out", tmp_path / "cli", "--no-figures")
    assert (tmp_path / "py" / "timeseries.csv").read_bytes() == (
        tmp_path / "cli" / "gusty_hover" / "timeseries.csv"
    ).read_bytes()


def test_the_result_knows_its_run():
    r = neuroquad.run("circle_wind", controller="se3", set=["duration_s=20"])
    s = r.summary
    assert (s["scenario"], s["controller"], s["steps"], s["completed"]) == ("circle_wind", "se3", 1000, True)
    assert r.completed and r.error is None
    assert r.timeseries["t"].shape == (1000,)
    assert r.timeseries["t"][-1] == pytest.approx(19.98)
    # The SE(3) baseline tracks the windy circle to a few centimetres once settled.
    assert 0.005 < s["pos_rmse_m"] < 0.1
    assert "Result(" in repr(r)


def test_to_pandas_has_every_column():
    pd = pytest.importorskip("pandas")
    r = neuroquad.run("circle_wind", controller="se3", set={"duration_s": 15})
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == r.columns
    assert len(df) == 750
    np.testing.assert_array_equal(df["T1"].to_numpy(), r.timeseries["T1"])


def test_scenarios_and_controllers_mirror_the_cli(cli):
    lines = cli("scenarios").stdout.strip().splitlines()
    assert neuroquad.scenarios() == dict(line.split("\t", 1) for line in lines)
    assert neuroquad.controllers() == neuroquad.CONTROLLERS
    assert "se3" in neuroquad.controllers()
