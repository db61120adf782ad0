"""Shared fixtures: the CLI binary the Python results are compared with, and scratch folders."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SOURCE = ROOT / "python"


def _built(folder):
    return any((folder / "neuroquad").glob("_core*.so")) or any((folder / "neuroquad").glob("_core*.pyd"))


# `python -m pytest` from inside python/ puts the source folder first on sys.path; without a
# built extension in it (a regular, not editable, install) `import neuroquad` would find the
# sources instead of the installed module. The tests test what is installed.
if not _built(SOURCE):
    sys.path[:] = [p for p in sys.path if pathlib.Path(p or os.getcwd()).resolve() != SOURCE]

# Fields of summary.json that measure the wall clock: the only ones two flights of one run may
# not share.
WALL_FIELDS = ("wall_s", "steps_per_s", "cost_s")


def _cli_path():
    env = os.environ.get("NEUROQUAD_CLI")
    if env:
        return pathlib.Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "neuroquad"
        if p.exists():
            return p
    return None


@pytest.fixture(scope="session")
def cli():
    """Run the `neuroquad` binary (NEUROQUAD_CLI, else target/{release,debug}/neuroquad)."""
    path = _cli_path()
    if path is None:
        pytest.skip("no neuroquad binary: build it (cargo build -p neuroquad) or set NEUROQUAD_CLI")
    if not path.exists():
        raise FileNotFoundError(f"NEUROQUAD_CLI={path} does not exist")

    def run(*args, check=True):
        return subprocess.run([str(path), *map(str, args)], capture_output=True, text=True, check=check)

    return run


def without_wall(summary):
    return {k: v for k, v in summary.items() if k not in WALL_FIELDS}
