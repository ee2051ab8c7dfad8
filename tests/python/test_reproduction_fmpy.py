"""The report's findings reproduced through FMI with the fmpy master of tools/cftsync/master.py, and the
Rust master (crates/cft-cosim) checked against that master.

1. The Rust master and the fmpy master make the same calls in the same order (Gauss-Seidel),
   so on the same scenario (scenarios/agreement.toml: scenario b's settings, 5 s, k switched
   on at 2.5 s) every column of the Rust master's signals.csv equals the fmpy master's at the
   same samples, to 1e-9 (in fact bit for bit).
2. Section 4.2 (scenario b, k = 0, 40 s, index over the last 10 s): adaptation cuts the error
   index of s1 (eq. 4.7) by at least an order of magnitude (the report's Table 4.1 shows three
   orders after 1000 s).
3. Section 5.2 / Table 5.1: with everything else equal, k = 0.1 instead of 0 lowers the index
   of the synchronization error e21 (scenario b settings with adaptation, 40 s).
4. Chapter 5: under quantisation and measurement noise (scenario c) the noise-robust law
   5.10/5.11 keeps theta_hat bounded, where the chapter-3 law 3.15 with the same noise drives
   it away by orders of magnitude within seconds (the reason chapter 5 exists).

Plus two checks of the master itself: the Jacobi ordering really delays tau by one sample,
and every start value of every shipped scenario names a variable of the FMUs.

The FMUs come from $CFT_FMU_DIR (default <repo>/build/fmus); a missing FMU fails.
"""

from __future__ import annotations

import subprocess
import time

import numpy as np
import pytest

from tools.cftsync import master as cf
from tools.cftsync import paths, scenario

TOL = 1e-9
SECTION_4_2 = 40.0  # s simulated
WINDOW = (30.0, 40.0)  # the last 10 s


def timed(f, *args, **kwargs):
    start = time.perf_counter()
    out = f(*args, **kwargs)
    return out, time.perf_counter() - start


# ------------------------------------------------------------------------ the master itself


def test_every_start_value_of_every_shipped_scenario_names_a_variable_of_the_fmus(fmus):
    plant, controller = fmus
    scenarios = sorted(paths.SCENARIOS.glob("*.toml"))
    assert scenarios, f"no scenario in {paths.SCENARIOS}"
    types = {"Real": (int, float), "Integer": (int,), "Enumeration": (int,), "Boolean": (bool,), "String": (str,)}
    for path in scenarios:
        sc = scenario.load(path)
        for run, setup in sc.runs():
            for inst, values in setup.items():
                fmu = plant if inst.startswith("plant") else controller
                for name, value in values.items():
                    v = fmu.vars.get(name)
                    assert v is not None, f"{path.name} ({run}): {inst} has no variable {name!r}"
                    assert v.causality in ("parameter", "input"), f"{path.name}: {inst}.{name} is {v.causality}"
                    ok = isinstance(value, types[v.type]) and not (v.type != "Boolean" and isinstance(value, bool))
                    assert ok, f"{path.name} ({run}): {inst}.{name} is {v.type}, given {value!r}"


def test_jacobi_ordering_applies_the_torque_of_the_previous_sample(fmus):
    """At t_n the plant's tau input is the controller's tau of t_n under Gauss-Seidel and
    that of t_{n-1} under Jacobi (the first step excepted: both get tau_0)."""
    setup = scenario.load("b-adaptation").variant("adaptive")
    signals = [f"{i}.tau[{k}]" for i in ("plant1", "plant2", "controller1", "controller2") for k in range(1, 5)]
    gs = cf.simulate(*fmus, setup, 0.5, signals=signals)
    jac = cf.simulate(*fmus, setup, 0.5, signals=signals, ordering="jacobi")
    applied_gs, computed_gs = gs.values[:, :8], gs.values[:, 8:]
    applied_j, computed_j = jac.values[:, :8], jac.values[:, 8:]
    assert np.array_equal(applied_gs, computed_gs)
    assert np.array_equal(applied_j[1:], computed_j[:-1])
    assert np.array_equal(applied_j[0], computed_j[0])
    # ... and the delay changes the trajectory (the comparison above is not vacuous).
    assert np.abs(computed_j - computed_gs).max() > 1e-3


# ------------------------------------------------------------------------ Rust vs fmpy


def test_rust_master_and_fmpy_agree_on_every_recorded_column(fmus, cosim, tmp_path):
    sc = scenario.load(paths.SCENARIOS / "agreement.toml")
    exe = cosim
    proc, wall_rust = timed(subprocess.run,
                            [str(exe), "run", str(paths.SCENARIOS / "agreement.toml"),
                             "--fmus", str(paths.fmu_dir()), "--out", str(tmp_path)],
                            cwd=paths.REPO, capture_output=True, text=True)
    assert proc.returncode == 0, f"cft-cosim failed:\n{proc.stdout}\n{proc.stderr}"
    columns = cf.all_outputs(*fmus)
    print(f"\nRust master: 2 variants x {sc.duration} s in {wall_rust:.1f} s wall (with plots)")
    for name, setup in sc.runs():
        csv = tmp_path / sc.name / name / "signals.csv"
        header = csv.read_text().split("\n", 1)[0].split(",")
        assert header == ["time", *columns], f"{csv}: columns differ from the FMUs' Real outputs"
        rust = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
        rec, wall = timed(cf.simulate, *fmus, setup, sc.duration, h=sc.step, every=sc.record_every)
        assert rust.shape == (len(rec.time), 1 + len(columns))
        assert np.array_equal(rust[:, 0], rec.time)
        diff = np.abs(rust[:, 1:] - rec.values)
        worst = int(np.argmax(diff.max(axis=0)))
        identical = int(np.sum(rust[:, 1:] == rec.values))
        print(f"{name}: {rust.shape[0]} samples x {len(columns)} columns, max |Rust - fmpy| = "
              f"{diff.max():.3e} (worst column {columns[worst]}), {identical}/{diff.size} values "
              f"bit-identical; fmpy {wall:.1f} s wall")
        assert np.isfinite(rust).all()
        assert diff.max() <= TOL, f"{name}: {columns[worst]} differs by {diff.max():.3e}"


# ------------------------------------------------------------------------ the findings


def k_from_start(k: float) -> dict[str, dict]:
    """Scenario b holds k = 0 until 200 s; this sets the first schedule entry to k."""
    return {f"controller{i}": {"k_schedule_k[1]": k} for i in (1, 2)}


@pytest.fixture(scope="module")
def section_4_2(fmus):
    """Scenario b for 40 s: without adaptation (k = 0), with (k = 0), with (k = 0.1)."""
    sc = scenario.load("b-adaptation")
    signals = list(cf.index_signals(1).values())
    runs = {"non-adaptive, k = 0": sc.variant("non-adaptive"),
            "adaptive, k = 0": sc.variant("adaptive"),
            "adaptive, k = 0.1": scenario.merge(sc.variant("adaptive"), k_from_start(0.1))}
    out = {}
    for name, setup in runs.items():
        rec, wall = timed(cf.simulate, *fmus, setup, SECTION_4_2, signals=signals)
        assert np.isfinite(rec.values).all(), name
        out[name] = cf.error_indices(rec, WINDOW)
        print(f"\n{name}: {SECTION_4_2:.0f} s in {wall:.1f} s wall; indices over {WINDOW} s: "
              + ", ".join(f"{k} {v:.4e}" for k, v in out[name].items()))
    return out


def test_adaptation_cuts_the_s1_error_index_of_scenario_b_tenfold_in_40_s(section_4_2):
    without, with_ = section_4_2["non-adaptive, k = 0"], section_4_2["adaptive, k = 0"]
    print(f"\ns1 index over {WINDOW} s: without adaptation {without['s1']:.4e} m^2, with "
          f"{with_['s1']:.4e} m^2: {without['s1'] / with_['s1']:.1f}x smaller; e11 "
          f"{without['e11'] / with_['e11']:.1f}x, e21 {without['e21'] / with_['e21']:.1f}x")
    assert without["s1"] >= 10.0 * with_["s1"]


def test_coupling_k_0_1_lowers_the_e21_sync_error_index(section_4_2):
    k0, k1 = section_4_2["adaptive, k = 0"], section_4_2["adaptive, k = 0.1"]
    print(f"\nwith adaptation, over {WINDOW} s: e21 k = 0 {k0['e21']:.4e}, k = 0.1 {k1['e21']:.4e} "
          f"({100 * (1 - k1['e21'] / k0['e21']):.1f} % lower); e11 {k0['e11']:.4e} -> {k1['e11']:.4e}, "
          f"e22 {k0['e22']:.4e} -> {k1['e22']:.4e} (report, Table 5.1: e21 lower, e11 slightly "
          f"lower, e22 slightly higher)")
    assert k1["e21"] < k0["e21"]


def test_robust_law_keeps_theta_hat_bounded_under_noise_where_the_chapter_3_law_diverges(fmus):
    """Scenario c (encoder quantisation, Gaussian position noise, gains 5.12/5.13, law
    5.10/5.11 with Lambda 5 / 2), 10 s with adaptation. theta_hat(0) = 1.5 theta already; the
    robust law keeps every adapted entry within +-50 % of its start, while the same run with
    the chapter-3 law (law = 1) moves them by more than 10 times their size."""
    sc = scenario.load("c-robust-noise")
    adapted = [f"controller{i}.theta_hat[{k}]" for i in (1, 2) for k in (1, 5, 9)]
    signals = adapted + ["controller1.s[1]", "controller2.s[1]", "controller1.tau[1]", "controller2.tau[1]"]
    law1 = {f"controller{i}": {"law": 1} for i in (1, 2)}
    # As in the report's experiments: velocities by raw backward differences (the scenario
    # file itself uses the low-pass estimator for its 700 s runs).
    raw = {f"controller{i}": {"velocity_estimator": 1} for i in (1, 2)}
    result = {}
    for name, setup in (("robust law 5.10/5.11", scenario.merge(sc.variant("adaptive"), raw)),
                        ("chapter-3 law 3.15", scenario.merge(scenario.merge(sc.variant("adaptive"), raw), law1))):
        rec, wall = timed(cf.simulate, *fmus, setup, 10.0, signals=signals, every=20)
        assert np.isfinite(rec.values).all(), name
        th = rec.values[:, :6]
        change = np.abs(th - th[0]).max(axis=0) / np.abs(th[0])
        result[name] = change
        print(f"\n{name}: max |theta_hat - theta_hat(0)| / |theta_hat(0)| per entry "
              f"{np.array2string(change, precision=3)}; max |s1| {np.abs(rec.values[:, 6:8]).max():.3e} m; "
              f"max |tau1| {np.abs(rec.values[:, 8:]).max():.3e} N; {wall:.1f} s wall")
    assert result["robust law 5.10/5.11"].max() < 0.5
    assert result["chapter-3 law 3.15"].max() > 10.0
