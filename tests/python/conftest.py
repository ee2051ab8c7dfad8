"""Fixtures shared by the Python suite.

The support package is ``tools.cftsync`` (the repository root is on the path: pytest.ini).
The FMUs come from $CFT_FMU_DIR (relative paths from the repository root; default
<root>/build/fmus); a missing FMU fails the test that needs it, never skips it. The Rust
master is $CFT_COSIM or target/release/cft-cosim, built if missing.
"""

from __future__ import annotations

import pathlib

import pytest

from tools.cftsync import paths
from tools.cftsync.fmu import Fmu, load_fmus


@pytest.fixture(scope="session")
def fmu_dir() -> pathlib.Path:
    """The FMU folder, with both FMUs in it."""
    d = paths.fmu_dir()
    for name in paths.FMU_FILES.values():
        if not (d / name).is_file():
            pytest.fail(paths.missing_fmu_message(d / name))
    return d


@pytest.fixture(scope="session")
def fmus(fmu_dir) -> tuple[Fmu, Fmu]:
    """(plant, controller), unpacked once for the session."""
    plant, controller = load_fmus(fmu_dir)
    yield plant, controller
    plant.close()
    controller.close()


@pytest.fixture(scope="session")
def cosim() -> str:
    """The Rust master's binary."""
    try:
        return str(paths.ensure_cosim())
    except FileNotFoundError as e:
        pytest.fail(str(e))
