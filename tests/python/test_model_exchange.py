"""The plant as Model Exchange through fmpy, an importer that integrates it with its own
solver (CVode), for the FMI 2.0 and the FMI 3.0 archive.

* Robot 1 with tau = 0 for 0.3 s: fmpy's CVode (relative tolerance 1e-9) on the Model
  Exchange interface and fmpy's Co-Simulation run of the same archive (the plant's own
  error-controlled integrator at the 2 kHz step) agree on the exact positions ``q`` to 1e-6
  at every output point.
* Robot 2 with tau = 0 leaves the valid model after about 0.4 s (M(q) stops being positive
  definite): the event indicator finds the crossing and fmpy's run ends there cleanly,
  before the stop time, with the states finite; the Co-Simulation step refuses the same
  place (fmi2Discard with fmi2Terminated).
* The directional derivatives through fmpy's API equal central differences of
  fmi2GetDerivatives through the same API.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from tools.cftsync import paths as cf_paths


def archives() -> list[tuple[str, str]]:
    d = cf_paths.fmu_dir()
    return [("FMI 2.0", str(d / "cft_plant.fmu")), ("FMI 3.0", str(d / "fmi3" / "cft_plant.fmu"))]


def positions(result, version: str) -> np.ndarray:
    """The four exact positions of a fmpy result, one column per joint."""
    if version == "FMI 3.0":
        return np.array(result["q"])
    return np.column_stack([result[f"q[{k}]"] for k in range(1, 5)])


def outputs(version: str) -> list[str]:
    return ["q"] if version == "FMI 3.0" else [f"q[{k}]" for k in range(1, 5)]


@pytest.mark.parametrize("version,path", archives())
def test_the_archive_declares_model_exchange_and_validates(version, path):
    md = read_model_description(path)
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    import re
    import zipfile

    with zipfile.ZipFile(path) as z:
        element = re.search(r"<ModelExchange [^>]*>", z.read("modelDescription.xml").decode())
    flag = "providesDirectionalDerivative" + ("s" if version == "FMI 3.0" else "")
    assert f'{flag}="true"' in element.group(0)
    assert validate_fmu(path) == []


@pytest.mark.parametrize("version,path", archives())
def test_cvode_on_model_exchange_matches_the_co_simulation_run(version, path):
    common = dict(stop_time=0.3, start_values={"robot": 1}, output=outputs(version))
    me = simulate_fmu(
        path, fmi_type="ModelExchange", relative_tolerance=1e-9, output_interval=1e-3, **common
    )
    cs = simulate_fmu(path, fmi_type="CoSimulation", output_interval=5e-4, **common)
    assert me["time"][-1] == pytest.approx(0.3)
    q_me, q_cs = positions(me, version), positions(cs, version)
    # The CS samples lie on the ME output grid (every second one).
    cs_on_grid = np.column_stack(
        [np.interp(me["time"], cs["time"], q_cs[:, k]) for k in range(4)]
    )
    assert np.all(np.isin(np.round(me["time"] / 5e-4), np.round(cs["time"] / 5e-4)))
    worst = np.max(np.abs(q_me - cs_on_grid))
    assert worst <= 1e-6, f"{version}: max |q_ME - q_CS| = {worst:.3e}"
    assert np.max(np.abs(q_me[-1] - q_me[0])) > 1e-2, "the robot moved"


@pytest.mark.parametrize("version,path", archives())
def test_leaving_the_valid_model_ends_the_model_exchange_run_at_the_event(version, path):
    me = simulate_fmu(
        path,
        fmi_type="ModelExchange",
        stop_time=2.0,
        relative_tolerance=1e-9,
        output_interval=1e-3,
        start_values={"robot": 2},
        output=outputs(version),
    )
    end = me["time"][-1]
    assert 0.2 < end < 1.0, f"{version}: the run should end where M(q) stops being PD, not at {end}"
    assert np.all(np.isfinite(positions(me, version)))
    # fmpy ends an FMI 2.0 Co-Simulation run at a step refused with fmi2Terminated (its
    # FMI 3.0 run raises instead): the FMI 2.0 archive's, the same binary, is the reference.
    cs = simulate_fmu(
        archives()[0][1],
        fmi_type="CoSimulation",
        stop_time=2.0,
        output_interval=5e-4,
        start_values={"robot": 2},
        output=outputs("FMI 2.0"),
    )
    # The Co-Simulation step is refused at the same place, to within a few steps.
    assert abs(cs["time"][-1] - end) < 5e-3, (cs["time"][-1], end)


def test_fmpy_reads_the_exact_jacobian_that_central_differences_of_the_derivatives_give():
    import ctypes

    from fmpy import extract
    from fmpy.fmi2 import FMU2Model

    path = archives()[0][1]
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(path)
    fmu = FMU2Model(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.modelExchange.modelIdentifier,
        instanceName="jacobian",
    )
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        rng = np.random.default_rng(3)
        x = np.array([0.1, 0.2, -0.9, -1.4, 0.1, -0.2, 0.3, -0.1]) + rng.uniform(-0.1, 0.1, 8)
        tau = rng.uniform(-10, 10, 4)
        knowns = [vr[f"q[{k}]"] for k in range(1, 5)] + [vr[f"qd[{k}]"] for k in range(1, 5)]
        knowns += [vr[f"tau[{k}]"] for k in range(1, 5)]
        unknowns = [vr[f"qd[{k}]"] for k in range(1, 5)] + [vr[f"qdd[{k}]"] for k in range(1, 5)]

        def derivatives(xs, taus):
            fmu.setReal(knowns[8:], list(taus))
            fmu.setContinuousStates((ctypes.c_double * 8)(*xs), 8)
            dx = (ctypes.c_double * 8)()
            fmu.getDerivatives(dx, 8)
            return np.array(dx[:])

        h = 1e-6
        for j in range(12):
            point = np.concatenate([x, tau])
            derivatives(point[:8], point[8:])
            seed = [0.0] * 12
            seed[j] = 1.0
            column = np.array(fmu.getDirectionalDerivative(unknowns, knowns, seed))
            plus, minus = point.copy(), point.copy()
            plus[j] += h
            minus[j] -= h
            central = (derivatives(plus[:8], plus[8:]) - derivatives(minus[:8], minus[8:])) / (2 * h)
            scale = max(1.0, np.max(np.abs(central)))
            assert np.max(np.abs(column - central)) <= 1e-6 * scale, (j, column, central)
    finally:
        fmu.terminate()
        fmu.freeInstance()
