"""Optional: the FMI Compliance Checker runs both FMI 2.0 FMUs without a complaint.

The checker (modelica-tools/FMUComplianceChecker, `fmuCheck.linux64`, on the FMI Library)
checks an FMU's modelDescription.xml, then simulates the FMU alone, with a fixed
communication step and the FMU's own start values, and writes its outputs to a CSV file.
What these tests pin:

- the controller and the plant: exit status 0, not one line at warning level or worse (from
  the checker or from the FMU through its logger), a CSV file on the 0.5 ms grid with finite
  values; the plant's file agrees with fmpy's `simulate_fmu` of the same FMU with the same
  settings, and a 1 % change of one Table B.1 parameter in the fmpy run breaks that agreement.
  The plant (robot 1, tau = 0) runs to 0.6 s here: unactuated, it falls until its inertia
  matrix is nearly singular at 0.6546 s, where its integrator's step collapses.
- that collapse is a terminal refusal: run to 1 s, the plant refuses the step from 0.6545 s
  with fmi2Discard and fmi2Terminated = true (no smaller communication step gets past that
  instant), and the checker ends the simulation there as a success (exit status 0).
- the terminal refusal: robot 1 pushed by tau[4] = -30 N.m (from an input file) reaches a
  configuration where M(q) is not positive definite; the plant refuses the step from
  0.2485 s with fmi2Discard and fmi2Terminated = true, and the checker ends the simulation
  there as a success (exit status 0), calls fmi2Terminate, and calls no fmi2DoStep after the
  refusal. The checker writes the output row of a step before it looks at the step's status,
  so its file has one more row, at 0.2490 s, that repeats the state at 0.2485 s.
- the limit: the checker cannot set a start value. Its input file may name parameters, but
  it sets every column before every step, and the FMU refuses to change a fixed parameter
  (such as `robot`) after initialization with fmi2Error, as FMI 2.0 requires.

The checker is not a Python package; it builds from its public sources (with the FMI
Library's). Point CFT_FMUCHECK at the executable to run these tests; without it they are
skipped, and the skip says so.
"""

from __future__ import annotations

import csv
import os
import pathlib
import re
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu

STEP = 5e-4

# A line at warning level or worse: the checker's own ("[WARNING][FMUCHK] ...") or a message
# of the FMU through the logger ("[FMU][category][FMU status:Discard] ...").
PROBLEM = re.compile(r"^\[(WARNING|ERROR|FATAL)\]|\[FMU status:(Warning|Discard|Error|Fatal)\]")


def checker() -> pathlib.Path:
    path = os.environ.get("CFT_FMUCHECK")
    if not path:
        pytest.skip("CFT_FMUCHECK is not set: the FMI Compliance Checker was not run")
    p = pathlib.Path(path)
    if not p.is_file():
        pytest.fail(f"CFT_FMUCHECK={path} is not a file")
    return p


class Run:
    """One run of the checker: its exit status, its log lines, its output table."""

    def __init__(self, tmp_path: pathlib.Path, fmu: pathlib.Path, stop_time: float,
                 log_level: int = 4, input_rows: list[list[object]] | None = None):
        out = tmp_path / "out.csv"
        args = [str(checker()), "-h", repr(STEP), "-s", repr(stop_time), "-n", "0",
                "-l", str(log_level), "-o", str(out), "-t", str(tmp_path)]
        if input_rows is not None:
            infile = tmp_path / "in.csv"
            with infile.open("w", newline="") as f:
                csv.writer(f).writerows(input_rows)
            args += ["-i", str(infile)]
        run = subprocess.run(args + [str(fmu)], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, timeout=300)
        self.returncode = run.returncode
        self.log = run.stdout
        self.lines = run.stdout.splitlines()
        self.problems = [line for line in self.lines if PROBLEM.search(line)]
        rows = list(csv.reader(out.open()))
        self.names = rows[0]
        self.table = np.array([[float(x) for x in row] for row in rows[1:]])

    def column(self, name: str) -> np.ndarray:
        return self.table[:, self.names.index(name)]


def assert_on_the_grid(times: np.ndarray, stop_time: float):
    steps = round(stop_time / STEP)
    assert len(times) == steps + 1, (len(times), times[-3:])
    np.testing.assert_allclose(times, STEP * np.arange(steps + 1), rtol=0, atol=1e-12)


def disagreement(run: Run, result: np.ndarray, n: int | None = None) -> dict[str, float]:
    """Each output's largest difference between the checker's and fmpy's runs over their
    first n rows (default: all), relative to 1 + the output's largest magnitude; rows are
    matched by position, their times checked."""
    n = len(run.table) if n is None else n
    assert len(result) >= n, (len(result), n)
    np.testing.assert_allclose(run.column("time")[:n], result["time"][:n], rtol=0, atol=1e-12)
    worst = {}
    for name in run.names[1:]:
        ours, theirs = run.column(name)[:n], result[name][:n]
        worst[name] = float(np.max(np.abs(ours - theirs)) / (1.0 + np.max(np.abs(theirs))))
    return worst


# The same FMU, the same steps, the same start values: the two runs differ only by rounding.
AGREE = 1e-9


def fmpy_run(fmu: pathlib.Path, run: Run, stop_time: float, **kwargs) -> np.ndarray:
    return simulate_fmu(str(fmu), stop_time=stop_time, output_interval=STEP,
                        output=run.names[1:], **kwargs)


def test_checker_reports_nothing_on_the_controller(tmp_path, fmu_dir):
    fmu = fmu_dir / "cft_controller.fmu"
    run = Run(tmp_path, fmu, stop_time=1.0)
    assert run.returncode == 0, run.log
    assert run.problems == [], run.problems
    assert "Simulation finished successfully at time 1" in run.log, run.log
    assert "FMU reported:\n\t0 warning(s) and error(s)" in run.log, run.log
    assert "Checker reported:\n\t0 Warning(s)\n\t0 Error(s)" in run.log, run.log
    assert_on_the_grid(run.column("time"), 1.0)
    assert np.all(np.isfinite(run.table))
    assert len(run.names) > 1 + 40, "every output is in the file"
    worst = disagreement(run, fmpy_run(fmu, run, 1.0))
    assert max(worst.values()) < AGREE, worst


def test_checker_run_of_the_falling_plant_agrees_with_fmpy_and_a_wrong_start_value_does_not(
        tmp_path, fmu_dir):
    fmu = fmu_dir / "cft_plant.fmu"
    run = Run(tmp_path, fmu, stop_time=0.6)
    assert run.returncode == 0, run.log
    assert run.problems == [], run.problems
    assert "Simulation finished successfully at time 0.6" in run.log, run.log
    assert "Checker reported:\n\t0 Warning(s)\n\t0 Error(s)" in run.log, run.log
    assert_on_the_grid(run.column("time"), 0.6)
    assert np.all(np.isfinite(run.table))
    # It really falls: link 5 (q[4]) swings by more than 0.4 rad.
    q4 = run.column("q[4]")
    assert abs(q4[-1] - q4[0]) > 0.4, (q4[0], q4[-1])

    worst = disagreement(run, fmpy_run(fmu, run, 0.6))
    assert max(worst.values()) < AGREE, worst
    # The comparison can tell: one Table B.1 parameter 1 % off in the fmpy run.
    wrong = disagreement(run, fmpy_run(fmu, run, 0.6, start_values={"theta_scale[1]": 1.01}))
    assert max(wrong.values()) > 1e3 * AGREE, wrong


def test_checker_ends_the_run_at_the_plants_terminal_refusal_without_an_error(
        tmp_path, fmu_dir):
    fmu = fmu_dir / "cft_plant.fmu"
    push = [["time", "tau[1]", "tau[2]", "tau[3]", "tau[4]"], [0, 0, 0, 0, -30], [1, 0, 0, 0, -30]]
    # Log level 6: the FMU's call log (category logCalls) shows which calls the checker made.
    run = Run(tmp_path, fmu, stop_time=1.0, log_level=6, input_rows=push)
    assert run.returncode == 0, run.problems
    assert len(run.problems) == 1, run.problems
    refusal = run.problems[0]
    assert "[FMU status:Discard] fmi2DoStep: step from 0.2485" in refusal, refusal
    assert "not positive definite" in refusal and "fmi2Terminated is now true" in refusal, refusal
    assert "FMU requests to terminate simulation at time 0.2485" in run.log
    assert "Simulation finished successfully at time 0.2485" in run.log
    assert "Checker reported:\n\t0 Warning(s)\n\t0 Error(s)" in run.log

    after = run.lines[run.lines.index(refusal) + 1:]
    calls = [line.split("] ", 1)[1] for line in after if "[logCalls]" in line]
    assert "fmi2GetBooleanStatus(s=3)" in calls, calls  # s = 3: fmi2Terminated
    assert "fmi2Terminate()" in calls, calls
    assert not any(call.startswith("fmi2DoStep") for call in calls), calls

    # The rows up to the last accepted time 0.2485 s, then the checker's row of the refused
    # step (0.2490 s), which repeats the state where the plant stayed.
    assert_on_the_grid(run.column("time"), 0.2490)
    assert np.all(np.isfinite(run.table))
    np.testing.assert_array_equal(run.table[-1, 1:], run.table[-2, 1:])
    assert run.column("min_eig_M")[-1] > 0, "the last state is a valid one"

    signals = np.array([tuple(row) for row in push[1:]],
                       dtype=[(name, float) for name in push[0]])
    result = fmpy_run(fmu, run, 1.0, input=signals)
    assert abs(result["time"][-1] - 0.2485) < 1e-9, result["time"][-3:]
    # fmpy repeats its last row too (at 0.2485 s): compare the rows up to 0.2485 s.
    worst = disagreement(run, result, n=len(run.table) - 1)
    assert max(worst.values()) < AGREE, worst


def test_checker_ends_the_unactuated_plant_where_its_integrator_step_collapses(
        tmp_path, fmu_dir):
    fmu = fmu_dir / "cft_plant.fmu"
    run = Run(tmp_path, fmu, stop_time=1.0)
    assert run.returncode == 0, run.problems
    assert len(run.problems) == 1, run.problems
    refusal = run.problems[0]
    # The checker sums its steps, so the refused step starts at 0.6545 s up to rounding.
    start = re.search(r"\[FMU status:Discard\] fmi2DoStep: step from (\S+) to", refusal)
    assert start and abs(float(start.group(1)) - 0.6545) < 1e-12, refusal
    assert "step size fell" in refusal and "fmi2Terminated is now true" in refusal, refusal
    assert "FMU requests to terminate simulation at time 0.6545" in run.log, run.log
    assert "Simulation finished successfully at time 0.6545" in run.log, run.log
    assert "Checker reported:\n\t0 Warning(s)\n\t0 Error(s)" in run.log, run.log
    # Up to the last accepted time, then the checker's repeated row at the refused step's end.
    assert_on_the_grid(run.column("time"), 0.6550)
    np.testing.assert_array_equal(run.table[-1, 1:], run.table[-2, 1:])
    assert np.all(np.isfinite(run.table))


def test_checker_cannot_set_the_fixed_parameter_robot_which_the_plant_refuses_after_start(
        tmp_path, fmu_dir):
    fmu = fmu_dir / "cft_plant.fmu"
    run = Run(tmp_path, fmu, stop_time=1.0, log_level=6,
              input_rows=[["time", "robot"], [0, 2], [1, 2]])
    assert run.returncode != 0
    # Set once before initialization (accepted), then again before the first step (refused).
    sets = [i for i, line in enumerate(run.lines) if "fmi2SetInteger(vr=[0], value=[2])" in line]
    assert len(sets) == 2, run.lines
    assert not any(PROBLEM.search(line) for line in run.lines[:sets[1]]), run.lines[:sets[1]]
    refusal = run.lines[sets[1] + 1]
    assert "[FMU status:Error]" in refusal, refusal
    assert "cannot set robot" in refusal and "StepComplete" in refusal, refusal
    assert not any("fmi2DoStep(" in line for line in run.lines)
    assert len(run.table) == 1, "only the start row was written"
