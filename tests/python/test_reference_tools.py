"""Optional: the FMI reference simulator stops cleanly where the falling plant cannot go on.

Robot 2 alone with tau = 0 (see test_terminal_stop.py): its step from 0.4035 s is refused
with fmi2Discard and fmi2Terminated = true, so

fmusim (Reference FMUs, v0.0.39) ends the simulation there with exit status 0 and an output
file whose last row is at 0.4035 s, and calls no fmi2DoStep after the refusal.

fmusim is not a Python package; it builds from the Reference FMUs' public sources. Point
CFT_FMUSIM at the executable to run this test; without it the test is skipped, and the skip
says so.
"""

import csv
import os
import pathlib
import subprocess

import pytest

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]


def plant_fmu() -> pathlib.Path:
    given = os.environ.get("CFT_FMU_DIR")
    folder = REPO_ROOT / given if given else REPO_ROOT / "build" / "fmus"
    fmu = folder / "cft_plant.fmu"
    if not fmu.is_file():
        pytest.fail(f"{fmu} missing (run `cargo run -p fmu-pack --release` first)")
    return fmu


def tool(variable: str) -> pathlib.Path:
    path = os.environ.get(variable)
    if not path:
        pytest.skip(f"{variable} is not set: this optional tool was not run")
    p = pathlib.Path(path)
    if not p.is_file():
        pytest.fail(f"{variable}={path} is not a file")
    return p


def test_fmusim_ends_the_falling_robot_2_at_its_first_refused_step(tmp_path):
    fmusim = tool("CFT_FMUSIM")
    out = tmp_path / "out.csv"
    run = subprocess.run(
        [str(fmusim), "--start-value", "robot", "2", "--output-interval", "5e-4",
         "--stop-time", "1", "--output-variable", "min_eig_M", "--output-file", str(out),
         "--log-fmi-calls", "--fmi-log-file", str(tmp_path / "calls.txt"), str(plant_fmu())],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120)
    assert run.returncode == 0, run.stdout
    assert "[Error]" not in run.stdout, run.stdout
    assert "fmi2Terminated is now true" in run.stdout, run.stdout
    rows = list(csv.reader(out.open()))
    t_end = float(rows[-1][0])
    assert abs(t_end - 0.4035) < 1e-9, rows[-3:]
    assert float(rows[-1][1]) > 0, "the last recorded state is a valid one"
    calls = (tmp_path / "calls.txt").read_text().splitlines()
    # The call log: "fmi2DoStep(...) -> Discard", then among the next calls
    # "fmi2GetBooleanStatus(s=3, value=1) -> OK" (s = 3 is fmi2Terminated), then
    # fmi2Terminate, and no fmi2DoStep after the refusal.
    refused = [i for i, line in enumerate(calls)
               if line.startswith("fmi2DoStep") and line.endswith("-> Discard")]
    assert len(refused) == 1, calls[-5:]
    after = calls[refused[0] + 1:]
    assert "fmi2GetBooleanStatus(s=3, value=1) -> OK" in after[:3], after[:3]
    assert not any(line.startswith("fmi2DoStep") for line in after), after
    assert any(line == "fmi2Terminate() -> OK" for line in after), after
