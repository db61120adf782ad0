"""`neuroquad.sweep` mirrors `neuroquad sweep`: the same rows, the same files."""

import json

import numpy as np
import pytest

import neuroquad


def test_a_sweep_writes_the_cli_files(cli, tmp_path):
    args = dict(vary={"plant.cd": (0.01, 0.1), "wind.mean_speed_m_s": [0.0, 2.0, 4.0]},
                controllers=["se3", "nominal-smc"], set={"duration_s": 20}, seed=3)
    s = neuroquad.sweep("circle_wind", 6, **args)
    s.write(tmp_path / "py")
    cli("sweep", "circle_wind", "--runs", 6, "--vary", "plant.cd=0.01..0.1", "--vary", "wind.mean_speed_m_s=0,2,4",
        "--controller", "se3", "--controller", "nominal-smc", "--set", "duration_s=20", "--seed", 3,
        "--out", tmp_path / "cli", "--no-figures")
    for f in ("sweep.csv", "sweep.json"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert len(s) == 12
    t = s.table
    assert list(t) == s.csv.splitlines()[0].split(",")
    assert set(t["wind.mean_speed_m_s"]) <= {0.0, 2.0, 4.0}
    assert np.all((0.01 <= t["plant.cd"]) & (t["plant.cd"] <= 0.1))
    stats = json.loads((tmp_path / "py" / "sweep.json").read_text())["results"]
    assert s.stats == stats
    assert s.definition["runs"] == 6


def test_a_sweep_goes_to_pandas():
    pd = pytest.importorskip("pandas")
    s = neuroquad.sweep("circle_wind", 3, vary=["plant.cd=0.01..0.1"], controllers="se3", set={"duration_s": 15})
    df = s.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 3
    assert df["completed"].all()
    assert df["pos_rmse_m"].between(0.0, 0.2).all()


def test_bad_sweep_input_names_the_key():
    # A varied key is sweep input (ValueError, as the CLI's exit code 2), named with its value.
    with pytest.raises(ValueError, match="vary plant.cdd=0"):
        neuroquad.sweep("circle_wind", 2, vary={"plant.cdd": (0.0, 1.0)})
    with pytest.raises(neuroquad.ScenarioError, match="plant.cdd"):
        neuroquad.sweep("circle_wind", 2, set={"plant.cdd": 1.0})
    with pytest.raises(ValueError, match="runs"):
        neuroquad.sweep("circle_wind", 0)
