"""pytest fixtures: a recorded biaxial_tiny run made by the grainscope under test.

The build sets GRAINSCOPE_BIN (the executable) and GRAINSCOPE_SOURCE (the source tree) when
ctest runs these tests (tests/CMakeLists.txt); python/ is put on sys.path here.
"""
import json
import os
import subprocess
import sys

import pytest

SOURCE = os.environ.get("GRAINSCOPE_SOURCE", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
sys.path.insert(0, os.path.join(SOURCE, "python"))


def grainscope_bin() -> str:
    b = os.environ.get("GRAINSCOPE_BIN")
    if not b:
        pytest.fail("GRAINSCOPE_BIN is not set: run these tests through ctest, or set it to build/app/grainscope")
    return b


def run_gs(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    r = subprocess.run([grainscope_bin(), *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        pytest.fail(f"grainscope {' '.join(args)} exited {r.returncode}:\n{r.stdout}\n{r.stderr}")
    return r


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> str:
    """biaxial_tiny run to its end (it records precursors and dense snapshots)."""
    path = str(tmp_path_factory.mktemp("run") / "tiny.h5")
    run_gs("run", os.path.join(SOURCE, "scenes", "biaxial_tiny.toml"), "-o", path, "--force", "--quiet")
    return path


@pytest.fixture(scope="session")
def tiny_info(tiny_run) -> dict:
    return json.loads(run_gs("info", tiny_run, "--json").stdout)
