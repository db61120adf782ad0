"""Nothing of the user's is replaced: the Python writers follow the library's ownership rule
(a folder neuroquad did not write is refused with ValueError), and a Python controller's
`name`, which names its folder in a comparison, is checked as a name that becomes a path."""

import pytest

import neuroquad
from se3_port import Se3Port

SHORT = {"duration_s": 1, "settle_s": 0}


def users_folder(p):
    (p / "src").mkdir(parents=True)
    (p / "precious.txt").write_text("my thesis")
    (p / "src" / "main.rs").write_text("fn main() {}")
    return p


def intact(p):
    assert (p / "precious.txt").read_text() == "my thesis"
    assert (p / "src" / "main.rs").read_text() == "fn main() {}"


def test_every_writer_refuses_a_folder_neuroquad_did_not_write(tmp_path):
    victim = users_folder(tmp_path / "victim")
    s = neuroquad.sweep("circle_wind", 2, controllers="se3", set=SHORT)
    with pytest.raises(ValueError, match="victim"):
        s.write(victim)
    with pytest.raises(ValueError, match="victim"):
        neuroquad.sweep("circle_wind", 2, controllers="se3", set=SHORT, out=victim)
    r = neuroquad.run("circle_wind", controller="se3", set=SHORT)
    with pytest.raises(ValueError, match="victim"):
        r.write(victim)
    with pytest.raises(ValueError, match="victim"):
        neuroquad.compare(["circle_wind"], ["se3"], set=SHORT, out=victim)
    intact(victim)
    # A folder neuroquad wrote is written again, with no flag.
    for _ in range(2):
        r.write(tmp_path / "run")
        s.write(tmp_path / "sweep")
    assert (tmp_path / "run" / ".neuroquad").is_file()


@pytest.mark.parametrize("name", ["ABSOLUTE", "../../victim", "", "-dash", "..", "a/b"])
def test_a_python_controllers_name_is_checked_as_a_path(tmp_path, name):
    victim = users_folder(tmp_path / "victim")
    params = neuroquad.Sim("circle_wind", set=SHORT).params
    builtin = neuroquad.run("circle_wind", controller="se3", set=SHORT)
    port = Se3Port(params, builtin.summary["params"])
    port.name = str(victim) if name == "ABSOLUTE" else name
    with pytest.raises(ValueError, match="name"):
        neuroquad.compare(["circle_wind"], ["se3", port], set=SHORT, out=tmp_path / "cmp")
    intact(victim)
    assert not (tmp_path / "cmp").exists()


def test_pytest_from_inside_python_tests_the_installed_module():
    import os
    import pathlib
    import subprocess
    import sys

    import neuroquad

    source = pathlib.Path(__file__).resolve().parents[1]
    here = pathlib.Path(neuroquad.__file__).resolve().parent
    if not any(p.suffix in (".so", ".pyd") for p in (source / "neuroquad").glob("_core*")):
        assert here != source / "neuroquad", "the tests imported the sources, not the installed module"
    if os.environ.get("NEUROQUAD_INNER_PYTEST"):
        return
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "tests/test_paths.py::test_pytest_from_inside_python_tests_the_installed_module"],
        cwd=source, capture_output=True, text=True, env={**os.environ, "NEUROQUAD_INNER_PYTEST": "1"},
    )
    assert out.returncode == 0, out.stdout + out.stderr
