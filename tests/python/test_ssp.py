"""The whole system as an SSP 1.0 archive (systems/ssp, tools/tuning/ssp.py), read
and run by three independent masters, each compared with the Rust master (cft-cosim):

* fmpy 0.3.32 (`fmpy.ssp`): reads and schema-validates the SSD and simulates it, but only
  with a parameter set handed to `simulate_ssp` (it ignores the SSD's ParameterBindings) and
  with every connector starting at 0.0 (the controllers see q = 0 on the first step);
* libcosim (libcosimpy): runs the .ssp archive with the first parameter set of each
  component; its C API cannot select another set;
* ecos (ecospy): runs the archive with any named set, `init(parameter_set=...)`.

libcosim and ecos exchange Jacobi-style (the torque is one 0.5 ms sample late, fmpy too),
so they agree with the Gauss–Seidel Rust master to within the effect of that delay (about
1e-4 of the signals here) and with each other to rounding. The limitations are documented in
docs/tuning.md; where a master cannot do something, a strict xfail says exactly what.
"""

from __future__ import annotations

import csv
import inspect
import math
import pathlib
import zipfile

import numpy as np
import pytest

from tools.cftsync import scenario
from tools.cftsync.paths import REPO
from tools.tuning import runner, ssp

T_END = 1.0  # simulated seconds of every run here
H = 5e-4


@pytest.fixture(scope="module")
def archive(fmu_dir) -> pathlib.Path:
    """build/cft.ssp, packed from the committed sources and the current FMUs."""
    return ssp.pack(REPO / "build" / "cft.ssp", fmu_dir)


@pytest.fixture(scope="module")
def rust(tmp_path_factory, fmu_dir, cosim) -> dict[str, dict[str, np.ndarray]]:
    """The Rust master's signals of sets b-adaptive and b-non-adaptive over T_END, every sample."""
    out = {}
    for set_name in ("b-adaptive", "b-non-adaptive"):
        scen, variant = ssp.SETS[set_name]
        keep = tmp_path_factory.mktemp(set_name)
        row = runner.run_case({"scenario": f"scenarios/{scen}.toml", "variant": variant, "duration": T_END,
                               "windows": [], "record_every": 1}, cosim=cosim, fmus=str(fmu_dir), keep=str(keep))
        assert row["status"] == "ok", row
        with open(keep / "case0" / "case0" / "signals.csv", newline="") as f:
            rows = list(csv.reader(f))
        data = np.array(rows[1:], dtype=float)
        out[set_name] = {name: data[:, i] for i, name in enumerate(rows[0])}
    return out


def at(signals: dict[str, np.ndarray], name: str, t: float) -> float:
    i = int(np.argmin(np.abs(signals["time"] - t)))
    assert abs(signals["time"][i] - t) < H / 2
    return float(signals[name][i])


POSITIONS = [f"plant{i}.q_meas[{j}]" for i in (1, 2) for j in range(1, 5)]
# What one 0.5 ms torque delay (Jacobi) changes in the positions over 1 s here: measured
# 3e-5 m on q1; the bound leaves a margin while staying far below the 0.08-1.2 amplitudes.
JACOBI_TOL = 1e-3


# ------------------------------------------------------------------------------ the files


def test_committed_sources_are_what_the_generator_writes_from_the_scenarios(fmu_dir):
    want = ssp.sources(fmu_dir)
    have = {p.relative_to(ssp.SOURCES).as_posix(): p.read_bytes()
            for p in ssp.SOURCES.rglob("*") if p.is_file()}
    assert sorted(have) == sorted(want), "run `python -m tools.tuning ssp --sources`"
    for rel in want:
        assert have[rel] == want[rel], f"{rel} is stale: run `python -m tools.tuning ssp --sources`"


def test_archive_holds_the_ssd_the_two_fmus_and_every_parameter_set(archive, fmu_dir):
    with zipfile.ZipFile(archive) as z:
        names = set(z.namelist())
        assert "SystemStructure.ssd" in names
        for f in ssp.FMU_FILES.values():
            assert z.read(f"resources/{f}") == (fmu_dir / f).read_bytes()
        for set_name in ssp.SETS:
            for comp in ssp.COMPONENTS:
                assert f"resources/{set_name}/{comp}.ssv" in names


def expected_connections() -> set[tuple[str, str, str, str]]:
    """The wiring of the 2+2 system, written out independently of tools/tuning/ssp.py."""
    out = set()
    for i in (1, 2):
        for j in range(1, 5):
            out.add((f"plant{i}", f"q_meas[{j}]", f"controller{i}", f"q[{j}]"))
            out.add((f"plant{i}", f"q_meas[{j}]", f"controller{3 - i}", f"q_other[{j}]"))
            out.add((f"controller{i}", f"tau[{j}]", f"plant{i}", f"tau[{j}]"))
    return out


def test_fmpy_validates_the_ssd_against_the_ssp_1_0_schema_and_reads_the_wiring(archive):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(archive), validate=True)
    comps = {e.name: e for e in ssd.system.elements}
    assert {n: c.source for n, c in comps.items()} == {
        "plant1": "resources/cft_plant.fmu", "plant2": "resources/cft_plant.fmu",
        "controller1": "resources/cft_controller.fmu", "controller2": "resources/cft_controller.fmu"}
    got = [(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections]
    assert len(got) == len(set(got)) == 24
    assert set(got) == expected_connections()


def test_every_parameter_set_carries_its_scenarios_start_values(archive):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(archive))
    for comp in ssd.system.elements:
        sets = [b.parameterValues[0] for b in comp.parameterBindings]
        assert [s.name for s in sets] == list(ssp.SETS), comp.name
        for s in sets:
            scen, variant = ssp.SETS[s.name]
            given = scenario.load(REPO / "scenarios" / f"{scen}.toml").variant(variant)[comp.name]
            values = {p.name: p for p in s.parameters}
            for name, value in given.items():
                p = values[name]
                if p.type == "Real":
                    assert float(p.value) == float(value), (comp.name, s.name, name)
                elif p.type == "Integer":
                    assert int(p.value) == value and not isinstance(value, bool), (comp.name, s.name, name)
                else:
                    assert p.type == "Boolean" and (p.value == "true") == value, (comp.name, s.name, name)


# ------------------------------------------------------------------------------ fmpy


def fmpy_parameter_set(archive: pathlib.Path, set_name: str):
    """The set as one fmpy ParameterSet with hierarchical names (component.variable), which
    is what fmpy's simulate_ssp expects: it does not apply the SSD's bindings itself."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    out = ParameterSet(name=set_name)
    for comp in read_ssd(str(archive)).system.elements:
        for b in comp.parameterBindings:
            for s in b.parameterValues:
                if s.name == set_name:
                    out.parameters += [Parameter(name=f"{comp.name}.{p.name}", type=p.type, value=p.value)
                                       for p in s.parameters]
    return out


@pytest.fixture(scope="module")
def fmpy_run(archive):
    from fmpy.ssp.simulation import simulate_ssp

    return simulate_ssp(str(archive), stop_time=T_END, step_size=H,
                        parameter_set=fmpy_parameter_set(archive, "b-adaptive"))


def test_fmpy_simulates_the_ssp_and_follows_the_rust_master_on_the_stiff_joints(fmpy_run, rust):
    """q2, q4, q5 (Kp 1000-12000) recover from fmpy's zero-input first step (see the xfail
    below) within a few ms; q1 (Kp = 1000 on the whole robot's mass) carries its kick for
    seconds, so it only has to stay on the trajectory's scale."""
    ref = rust["b-adaptive"]
    t = fmpy_run["time"]
    assert t[-1] >= T_END - 1.5 * H
    for name in POSITIONS:
        assert np.all(np.isfinite(fmpy_run[name])), name
    for i in (1, 2):
        for j in (2, 3, 4):
            name = f"plant{i}.q_meas[{j}]"
            for tt in (0.5, T_END - H):
                # a row of simulate_ssp holds the outputs *after* the step from its time
                k = int(np.argmin(np.abs(t - tt)))
                assert fmpy_run[name][k] == pytest.approx(at(ref, name, round(t[k] / H) * H + H), abs=2e-3), name
        name = f"plant{i}.q_meas[1]"
        assert np.max(np.abs(fmpy_run[name] - at(ref, name, 0.0))) < 0.08


@pytest.mark.xfail(strict=True, reason="fmpy 0.3.32 simulate_ssp starts every connector at 0.0 and "
                   "sets inputs only before each doStep, so at t = 0 the controllers get q = q_other = 0 "
                   "instead of the plants' initial positions and command a torque spike")
def test_fmpy_gives_the_controllers_the_plants_initial_positions(fmpy_run, rust):
    ref = rust["b-adaptive"]
    first = slice(0, 10)  # 5 ms
    for i in (1, 2):
        for j in range(1, 5):
            name = f"controller{i}.tau[{j}]"
            assert np.max(np.abs(fmpy_run[name][first])) <= 2 * np.max(np.abs(ref[name][first])) + 1.0, name


@pytest.mark.xfail(strict=True, reason="fmpy 0.3.32 simulate_ssp ignores ssd:ParameterBindings: "
                   "parameters come only from its parameter_set argument")
def test_fmpy_applies_the_ssds_own_parameter_bindings(archive, fmpy_run):
    from fmpy.ssp.simulation import simulate_ssp

    res = simulate_ssp(str(archive), stop_time=0.1, step_size=H)
    n = len(res)
    for name in POSITIONS:
        np.testing.assert_allclose(res[name], fmpy_run[name][:n], atol=1e-9, err_msg=name)


# ------------------------------------------------------------------------------ libcosim


@pytest.fixture(scope="module")
def libcosim_last(archive):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_ssp_file(str(archive), step_size=int(round(H * 1e9)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.simulate_until(int(round(T_END * 1e9)))
    out = {}
    for s in ex.slave_infos():
        comp = s.name.decode()
        refs = {v.name.decode(): v.reference for v in ex.slave_variables(s.index)}
        for var in ("q_meas[1]", "q_meas[2]", "q_meas[3]", "q_meas[4]", "theta_hat[1]"):
            if var in refs:
                out[f"{comp}.{var}"] = obs.last_real_values(s.index, [refs[var]])[0]
    return out


def test_libcosim_runs_the_archive_with_the_first_parameter_set(libcosim_last, rust):
    """The first binding is b-adaptive: q1's B_v1 estimate adapts as in the Rust master's
    b-adaptive run (it stays put in b-non-adaptive, the second, and in d-non-adaptive, the
    last binding, which a strict reading of SSP 1.0 would leave in effect)."""
    ref = rust["b-adaptive"]
    for name in POSITIONS:
        assert libcosim_last[name] == pytest.approx(at(ref, name, T_END), abs=JACOBI_TOL), name
    frozen = at(rust["b-non-adaptive"], "controller1.theta_hat[1]", T_END)
    adapted = at(ref, "controller1.theta_hat[1]", T_END)
    assert abs(adapted - frozen) > 0.5
    assert libcosim_last["controller1.theta_hat[1]"] == pytest.approx(adapted, abs=0.1 * abs(adapted - frozen))


@pytest.mark.xfail(strict=True, reason="libcosimpy 0.0.6 / libcosim's C API (cosim_ssp_execution_create, "
                   "cosim_ssp_fixed_step_execution_create) take no parameter-set name: only each "
                   "component's first ParameterBinding (b-adaptive) can be run")
def test_libcosim_can_select_a_named_parameter_set():
    from libcosimpy.CosimExecution import CosimExecution

    params = inspect.signature(CosimExecution.from_ssp_file).parameters
    assert any("parameter" in p for p in params), list(params)


# ------------------------------------------------------------------------------ ecos


def ecos_run(archive: pathlib.Path, set_name: str) -> dict[str, float]:
    from ecospy.EcosSimulation import EcosSimulation

    with EcosSimulation(ssp_path=str(archive), step_size=H) as sim:
        sim.init(parameter_set=set_name)
        sim.step_until(T_END)
        assert math.isclose(sim.get_time(), T_END, abs_tol=H / 2)
        out = {}
        for name in [*POSITIONS, "controller1.theta_hat[1]"]:
            comp, var = name.split(".", 1)
            out[name] = sim.get_real(f"{comp}::{var}")
        sim.terminate()
    return out


@pytest.fixture(scope="module")
def ecos_runs(archive):
    return {s: ecos_run(archive, s) for s in ("b-adaptive", "b-non-adaptive")}


def test_ecos_runs_the_archive_with_each_named_parameter_set(ecos_runs, rust):
    for set_name, got in ecos_runs.items():
        ref = rust[set_name]
        for name in POSITIONS:
            assert got[name] == pytest.approx(at(ref, name, T_END), abs=JACOBI_TOL), (set_name, name)
    frozen = at(rust["b-non-adaptive"], "controller1.theta_hat[1]", T_END)
    adapted = at(rust["b-adaptive"], "controller1.theta_hat[1]", T_END)
    assert ecos_runs["b-non-adaptive"]["controller1.theta_hat[1]"] == pytest.approx(frozen, rel=1e-12)
    assert ecos_runs["b-adaptive"]["controller1.theta_hat[1]"] == pytest.approx(
        adapted, abs=0.1 * abs(adapted - frozen))


def test_libcosim_and_ecos_run_the_same_jacobi_exchange(libcosim_last, ecos_runs):
    for name in [*POSITIONS, "controller1.theta_hat[1]"]:
        assert libcosim_last[name] == pytest.approx(ecos_runs["b-adaptive"][name], rel=1e-9, abs=1e-12), name
