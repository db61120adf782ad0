"""Something to see: the environment's image and a run's figures come from the CLI's plot code
(the same 3-D path figure, the same figure files)."""

import os
import pathlib

import numpy as np
import pytest

import neuroquad

gym = pytest.importorskip("gymnasium")
import neuroquad.gym  # noqa: E402


def _png_size(path):
    head = pathlib.Path(path).read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_rgb_array_draws_the_path_as_the_cli_figure_does(tmp_path):
    env = gym.make("neuroquad/Track-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.zeros(4, np.float32))
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    # Not a blank canvas: the background, the axes and the two paths make several colours.
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20
    # The CLI's path_3d.png has the same size: one figure, two outputs.
    r = neuroquad.run("circle_wind", controller="se3", set={"duration_s": 1.0, "settle_s": 0.0})
    r.figures(tmp_path / "run")
    w, h = _png_size(tmp_path / "run" / "path_3d.png")
    assert img.shape[:2] == (h, w)
    # The image changes as the vehicle flies on.
    for _ in range(10):
        env.step(np.full(4, 0.1, np.float32))
    assert not np.array_equal(env.render(), img)


def test_a_results_figures_are_the_clis_files(tmp_path, cli):
    r = neuroquad.run("circle_wind", controller="se3", set={"duration_s": 2.0, "settle_s": 0.0})
    out = r.write(tmp_path / "py")
    r.figures(out)
    cli("run", "circle_wind", "--controller", "se3", "--set", "duration_s=2", "--set", "settle_s=0", "--out", tmp_path / "cli")
    mine = sorted(p.name for p in pathlib.Path(out).glob("*.png"))
    theirs = sorted(p.name for p in (tmp_path / "cli" / "circle_wind").glob("*.png"))
    assert mine == theirs and "path_3d.png" in mine
    for name in mine:
        assert (pathlib.Path(out) / name).read_bytes() == (tmp_path / "cli" / "circle_wind" / name).read_bytes(), name


def test_figures_refuse_a_folder_neuroquad_did_not_write(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    r = neuroquad.run("circle_wind", controller="se3", set={"duration_s": 0.5, "settle_s": 0.0})
    with pytest.raises(ValueError):
        r.figures(mine)
    assert (mine / "notes.txt").read_text() == "keep me" and not (mine / "path_3d.png").exists()


def test_human_without_a_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if os.sys.platform in ("darwin", "win32"):
        pytest.skip("a desktop platform always has a display")
    with pytest.raises(RuntimeError, match="render_mode='human' needs a display"):
        neuroquad.gym.TrackEnv(render_mode="human")
    with pytest.raises(ValueError, match="render_mode: 'ansi'"):
        neuroquad.gym.TrackEnv(render_mode="ansi")
