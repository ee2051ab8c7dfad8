"""A generic master stops cleanly where the plant cannot go on.

Robot 2, unactuated (tau = 0), released at rest at the Table 4.1 start, falls into a
configuration where the published inertia matrix M(q) is not positive definite. The plant
refuses that step with fmi2Discard and answers fmi2Terminated = true, so fmpy's
`simulate_fmu` (which asks fmi2GetBooleanStatus(fmi2Terminated) after a discard) ends the
run at the last accepted time instead of calling fmi2DoStep again and failing with fmi2Error.

The optional tools check the same with fmusim (`test_reference_tools.py`) and the FMI
Compliance Checker (`test_compliance_checker.py`).
"""

import os
import pathlib

import numpy as np
import pytest
from fmpy import simulate_fmu

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]


def plant_fmu() -> pathlib.Path:
    given = os.environ.get("CFT_FMU_DIR")
    folder = REPO_ROOT / given if given else REPO_ROOT / "build" / "fmus"
    fmu = folder / "cft_plant.fmu"
    if not fmu.is_file():
        pytest.fail(f"{fmu} missing (run `cargo run -p fmu-pack --release` first)")
    return fmu


def test_simulate_fmu_ends_cleanly_at_the_first_refused_step_of_the_falling_robot_2():
    messages = []

    def logger(component, instance, status, category, message):
        messages.append((status, message.decode(errors="replace")))

    # No exception: an fmi2Error anywhere would raise FMICallException.
    result = simulate_fmu(str(plant_fmu()), start_values={"robot": 2}, stop_time=1.0,
                          output_interval=5e-4, output=["q[4]", "min_eig_M"],
                          logger=logger, debug_logging=False)
    t_end = result["time"][-1]
    # It fell for about 0.4 s (the step from 0.4035 s is the first one refused).
    assert 0.40 < t_end < 0.41, t_end
    assert t_end < 1.0, "the run was not cut short"
    assert np.all(np.isfinite(result["min_eig_M"]))
    assert result["min_eig_M"][-1] > 0, "the last accepted state is a valid one"
    refusals = [m for _, m in messages if "refused" in m]
    assert refusals, messages
    assert "positive definite" in refusals[-1] and "fmi2Terminated is now true" in refusals[-1], \
        refusals[-1]
    assert f"stays at t = {t_end:g} s" in refusals[-1], (t_end, refusals[-1])
