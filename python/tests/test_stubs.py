"""The type stubs describe the native module as it is (mypy's stubtest compares every name,
signature and default against the runtime)."""

import subprocess
import sys

import pytest


def test_the_stubs_match_the_module(tmp_path):
    pytest.importorskip("mypy")
    # From a neutral folder: inside python/ the sources would shadow the installed module.
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "neuroquad._core"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_package_is_typed():
    import importlib.resources

    assert importlib.resources.files("neuroquad").joinpath("py.typed").is_file()
