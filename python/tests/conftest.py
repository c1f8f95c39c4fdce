"""Fixtures of the Python module's tests: the clraster CLI they compare with, the bundled scenes,
and one renderer for the session (tests skip where no OpenCL device is installed)."""

import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("CLRASTER_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture(scope="session")
def clraster():
    import clraster

    return clraster


@pytest.fixture(scope="session")
def cli():
    """Runs the clraster executable: cli(args...) -> CompletedProcess (text)."""
    binary = os.environ.get("CLRASTER_BINARY", str(SOURCE_DIR / "build" / "clraster"))
    if not os.path.exists(binary):
        pytest.fail(f"no clraster executable at {binary} (set CLRASTER_BINARY)")

    def run(*args, check=True):
        result = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        if check and result.returncode != 0:
            raise AssertionError(f"clraster {' '.join(map(str, args))} failed: {result.stderr}")
        return result

    return run


@pytest.fixture(scope="session")
def renderer(clraster):
    if not clraster.devices():
        pytest.skip("no OpenCL device")
    return clraster.Renderer()


def scene_path(name):
    path = SOURCE_DIR / "scenes" / name / f"{name}.gltf"
    assert path.exists(), f"missing bundled scene {path}"
    return path
