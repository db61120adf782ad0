"""Bad input raises ScenarioError (a ValueError) naming the key, with the CLI's message."""

import pytest

import neuroquad


@pytest.mark.parametrize(
    "settings, key",
    [
        ({"plant.cdd": 0.1}, "plant.cdd"),
        ({"plant.cd": -1.0}, "plant.cd"),
        (["airframe.mass_kg=-2"], "airframe.mass_kg"),
        ({"events[3].t_s": 1.0}, "events[3].t_s"),
    ],
)
def test_a_bad_setting_names_its_key_as_the_cli_does(cli, tmp_path, settings, key):
    with pytest.raises(neuroquad.ScenarioError) as info:
        neuroquad.run("circle_wind", set=settings)
    err = info.value
    assert isinstance(err, ValueError)
    assert key in str(err)
    assert err.key == key
    sets = settings if isinstance(settings, list) else [f"{k}={v}" for k, v in settings.items()]
    args = ["run", "circle_wind", "--out", tmp_path]
    for s in sets:
        args += ["--set", s]
    out = cli(*args, check=False)
    assert out.returncode == 2
    assert str(err) in out.stderr


def test_a_bad_file_names_its_key(cli, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\nduration_s = 20.0\n[plant]\nflap_angel_deg = 5.0\n[trajectory.path]\nkind = "hover"\n')
    with pytest.raises(neuroquad.ScenarioError) as info:
        neuroquad.Sim(path)
    assert "flap_angel_deg" in str(info.value)
    out = cli("run", path, "--out", tmp_path / "o", check=False)
    assert out.returncode == 2 and str(info.value) in out.stderr


def test_unknown_names_list_what_exists():
    with pytest.raises(neuroquad.ScenarioError, match="rossler, circle_wind"):
        neuroquad.run("circle_wnd")
    with pytest.raises(neuroquad.ScenarioError, match="unknown controller `pid`") as info:
        neuroquad.run("circle_wind", controller="pid")
    assert info.value.key == "controller.name"
    with pytest.raises(TypeError):
        neuroquad.run("circle_wind", controller=42)
    with pytest.raises(ValueError, match="reward.positon"):
        neuroquad.Env("circle_wind", reward={"positon": 1.0})
    with pytest.raises(ValueError, match="action"):
        neuroquad.Env("circle_wind", action="torques")
    with pytest.raises(ValueError, match="rate_gains"):
        neuroquad.Env("circle_wind", action="rates", rate_gains=(20.0, 20.0, 500.0))


def test_stepping_an_ended_episode_raises():
    sim = neuroquad.Sim("circle_wind", set={"duration_s": 11})
    sim.reset()
    while sim.running:
        sim.step([sim.hover_thrust] * 4)
    with pytest.raises(neuroquad.EpisodeEnded):
        sim.step([3.5] * 4)
    with pytest.raises(ValueError, match="four thrusts"):
        sim.reset() and sim.step([3.5] * 3)
    with pytest.raises(ValueError, match="not finite"):
        sim.step([3.5, 3.5, float("nan"), 3.5])
