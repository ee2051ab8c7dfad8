"""Compliance of every built FMU with FMI 2.0 Co-Simulation, as third-party tools see it.

For each .fmu in $CFT_FMU_DIR (relative paths from the repository root; default
<repo>/build/fmus, where `cargo run -p fmu-pack --release` writes them):

* fmpy's validator (XSD schema + semantic rules) reports no problem;
* `fmutool -input X -check` (fmu-manipulation-toolbox) says it is compliant;
* fmpy's FMU2Slave loads the shared library, finds every FMI 2.0 Co-Simulation function
  and instantiates it;
* the shared library exports the FMI 2.0 Co-Simulation functions and, since the same file
  serves the FMI 3.0 archive, the FMI 3.0 functions (the one list of their names,
  `FMI3_FUNCTIONS` in crates/fmi-runtime/src/names.rs), and nothing else.

An empty or missing folder is a failure, never a skip: no FMU means nothing was tested.
"""

import pathlib
import re
import shutil
import subprocess
import sys
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from tools.cftsync.paths import REPO, fmu_dir

FMUS = sorted(fmu_dir().glob("*.fmu"))
# With no FMU, one placeholder parameter makes every test run and fail (instead of pytest
# skipping an empty parameter set).
PARAMS = FMUS or [None]
IDS = [p.name for p in FMUS] or ["no-fmu"]

def listed_functions(version: int) -> list[str]:
    """The names of `FMI{version}_FUNCTIONS` in crates/fmi-runtime/src/names.rs, the one list
    the runtime exports (checked there against the count the array declares): FMI 2.0's
    common, Model Exchange and Co-Simulation functions; every function of
    `fmi3FunctionTypes.h`."""
    text = (REPO / "crates" / "fmi-runtime" / "src" / "names.rs").read_text()
    pattern = rf"pub const FMI{version}_FUNCTIONS: \[&str; (\d+)\] = \[(.*?)\];"
    match = re.search(pattern, text, re.S)
    assert match, f"FMI{version}_FUNCTIONS not found in crates/fmi-runtime/src/names.rs"
    names = re.findall(rf'"(fmi{version}\w+)"', match.group(2))
    assert len(names) == int(match.group(1)), names
    return names


def require(fmu):
    if fmu is None:
        pytest.fail(f"no .fmu file in {fmu_dir()} (run `cargo run -p fmu-pack --release` first)")
    return fmu


def shared_library_entry(fmu: pathlib.Path) -> str:
    md = read_model_description(str(fmu))
    assert md.coSimulation is not None, "not a Co-Simulation FMU"
    return f"binaries/linux64/{md.coSimulation.modelIdentifier}.so"


@pytest.mark.parametrize("fmu", PARAMS, ids=IDS)
def test_fmpy_validation_reports_no_problem(fmu):
    problems = validate_fmu(str(require(fmu)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("fmu", PARAMS, ids=IDS)
def test_fmutool_check_says_compliant(fmu):
    fmu = require(fmu)
    fmutool = pathlib.Path(sys.executable).parent / "fmutool"
    command = str(fmutool) if fmutool.exists() else shutil.which("fmutool")
    assert command, "fmutool (fmu-manipulation-toolbox) is not installed"
    run = subprocess.run([command, "-input", str(fmu), "-check"],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    out = run.stdout
    # fmutool logs "ERROR | ..." per violation and exits 7 when -check found any.
    assert run.returncode == 0, out
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out
    assert "ERROR" not in out, out


@pytest.mark.parametrize("fmu", PARAMS, ids=IDS)
def test_fmpy_loads_every_function_and_instantiates(fmu, tmp_path):
    fmu = require(fmu)
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu), unzipdir=str(tmp_path / "unzipped"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="compliance")
    # fmpy looks functions up lazily, so resolve each one explicitly.
    missing = [name for name in listed_functions(2) if not hasattr(slave.dll, name)]
    assert missing == [], f"unresolved fmi2 functions: {missing}"
    assert slave.fmi2GetVersion() == b"2.0"
    assert slave.fmi2GetTypesPlatform() == b"default"
    slave.instantiate()
    try:
        assert slave.component is not None
    finally:
        slave.freeInstance()


@pytest.mark.parametrize("fmu", PARAMS, ids=IDS)
def test_shared_library_exports_only_the_fmi2_and_fmi3_functions(fmu, tmp_path):
    fmu = require(fmu)
    entry = shared_library_entry(fmu)
    with zipfile.ZipFile(fmu) as z:
        assert entry in z.namelist(), f"{entry} missing from the archive"
        library = pathlib.Path(z.extract(entry, tmp_path))
    nm = subprocess.run(["nm", "-D", "--defined-only", str(library)],
                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, check=True)
    exported = {}
    for line in nm.stdout.splitlines():
        fields = line.split()
        if len(fields) != 3:
            continue
        _, kind, name = fields
        exported[name.split("@")[0]] = kind
    # A Rust cdylib's version script exports only #[no_mangle] items; nothing else should
    # appear. Absolute symbols ("A") would only be version-node names, not code or data, so
    # they are the one kind tolerated here.
    wanted = listed_functions(2) + listed_functions(3)
    leaked = sorted(name for name, kind in exported.items() if kind != "A" and name not in wanted)
    assert leaked == [], f"symbols other than the FMI 2.0 and FMI 3.0 functions exported: {leaked}"
    text = {name for name, kind in exported.items() if kind in "TtWi"}
    missing = [name for name in wanted if name not in text]
    assert missing == [], f"fmi2/fmi3 functions not exported as code: {missing}"
