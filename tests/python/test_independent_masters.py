"""The 2+2 system in two independent co-simulation masters, libcosim (libcosimpy) and ecos
(ecospy), 10 s at 2 kHz with scenario b's start values (variant "adaptive"), compared with
the fmpy master of tools/cftsync/master.py.

Both masters are Jacobi (see independent_masters.py for where in their sources): all
instances step, then all outputs go to the connected inputs, so the controller's
direct-feedthrough torque reaches the plant one sample late. The comparison is therefore with
the fmpy master in the same ordering ("jacobi"), recording where each master reads its
signals (libcosim: after fmi2DoStep, before the next inputs; ecos: after it has set the new
inputs) and with each master's own rounding of time (libcosim: integer nanoseconds, the step
size passed to fmi2DoStep being t_{n+1} - t_n in doubles; ecos: t_{n+1} = t_n + h). With
that, the agreement must be within 1e-9 (it is bit for bit). The tests also print how far
each master is from the Rust master's ordering (Gauss-Seidel) and from fmpy's plain clock
t_n = n h, and assert that the Gauss-Seidel trajectory is clearly different (the masters
really are Jacobi).

libcosim runs from the shipped systems/b-adaptation/OspSystemStructure.xml (start values as
<InitialValues>); ecos from its structure API, with the start values as a parameter set. Each
master runs in its own process while the fmpy runs go on here. A master that cannot be
installed, loaded or run here FAILS the test with its own error (never a skip).
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np
import pytest

from tools import systems as cs
from tools.cftsync import master as cf
from tools.cftsync import paths, scenario

DURATION = 10.0
TOL = 1e-9
ECOS_EVERY = 10  # ecos is read through one ctypes call per value: every 10th sample
DRIVER = pathlib.Path(__file__).resolve().parent / "independent_masters.py"
SETUP_HINT = ("install the project's Python and Debian packages with scripts/setup.sh "
              "(libcosimpy and ecospy from tests/python/requirements.txt; ecospy needs Debian's libtbb12)")


def signals() -> list[str]:
    """The plants' positions and velocities, the controllers' torques, s, e_sync, the adapted
    q1 friction estimates, k and the running s1 index."""
    out = [f"plant{i}.{v}[{k}]" for i in (1, 2) for v in ("q", "qd") for k in range(1, 5)]
    for i in (1, 2):
        out += [f"controller{i}.{v}[{k}]" for v in ("tau", "s", "e_sync") for k in range(1, 5)]
        out += [f"controller{i}.theta_hat[{k}]" for k in (1, 5, 9)]
        out += [f"controller{i}.k_now", f"controller{i}.index_s[1]"]
    return out


SIGNALS = signals()
POSITIONS = [j for j, s in enumerate(SIGNALS) if s.startswith("plant") and ".q[" in s]


@pytest.fixture(scope="module")
def setup():
    return scenario.load(cs.SHIPPED_SCENARIO).variant(cs.SHIPPED_VARIANT)


@pytest.fixture(scope="module")
def gauss_seidel(fmus, setup):
    """The Rust master's ordering and clock, every sample."""
    return cf.simulate(*fmus, setup, DURATION, signals=SIGNALS)


class Master:
    """An independent master running in its own process (independent_masters.py)."""

    def __init__(self, name: str, spec: dict, tmp: pathlib.Path):
        self.name = name
        self.out = tmp / f"{name}.npz"
        spec = {"master": name, "duration": DURATION, "step": cf.H, "signals": SIGNALS,
                "out": str(self.out), **spec}
        path = tmp / f"{name}.json"
        path.write_text(json.dumps(spec))
        self.start = time.perf_counter()
        # The driver imports tools.cftsync: the repository root on its path.
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(paths.REPO), os.environ.get("PYTHONPATH")]))}
        self.proc = subprocess.Popen([sys.executable, str(DRIVER), str(path)], env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def result(self) -> dict:
        stdout, stderr = self.proc.communicate()
        self.wall = time.perf_counter() - self.start
        if self.proc.returncode != 0 or not self.out.is_file():
            pytest.fail(f"{self.name} could not run the 2+2 system here (exit code "
                        f"{self.proc.returncode}):\n{stderr[-4000:]}{stdout[-1000:]}\nHint: {SETUP_HINT}")
        with np.load(self.out) as z:
            return {k: z[k] for k in z.files}


def timed_sim(fmus, setup, **kwargs):
    """An fmpy run of DURATION with SIGNALS, and its wall time."""
    start = time.perf_counter()
    rec = cf.simulate(*fmus, setup, DURATION, signals=SIGNALS, **kwargs)
    return rec, time.perf_counter() - start


def max_diff(a: np.ndarray, b: np.ndarray, cols=slice(None)) -> tuple[float, str]:
    d = np.abs(a[:, cols] - b[:, cols])
    j = int(np.argmax(d.max(axis=0)))
    names = np.array(SIGNALS)[cols]
    return float(d.max()), str(names[j])


def osp_file(fmus, tmp: pathlib.Path) -> pathlib.Path:
    """The shipped file when the FMUs are where it points, else a copy pointing at them."""
    if paths.fmu_dir().resolve() == (paths.REPO / "build" / "fmus").resolve():
        return cs.SHIPPED_OSP
    text = cs.osp_system_structure(scenario.load(cs.SHIPPED_SCENARIO), cs.SHIPPED_VARIANT, *fmus,
                                   {"plant": fmus[0].path.resolve().as_uri(),
                                    "controller": fmus[1].path.resolve().as_uri()})
    path = tmp / "OspSystemStructure.xml"
    path.write_text(text)
    return path


def test_shipped_osp_system_structure_is_written_from_scenario_b(fmus):
    """systems/b-adaptation/OspSystemStructure.xml holds scenario b's start values (variant
    "adaptive") and the report's wiring; regenerate it with `python -m tools.systems`."""
    shipped = cs.SHIPPED_OSP.read_text()
    assert shipped == cs.shipped_osp_text(*fmus), (
        f"{cs.SHIPPED_OSP} is not what tools/systems.py writes from scenarios/{cs.SHIPPED_SCENARIO}.toml")
    assert shipped.count("<VariableConnection>") == 24


def test_libcosim_is_a_jacobi_master_and_matches_fmpy_in_its_ordering(fmus, setup, gauss_seidel, tmp_path):
    master = Master("libcosim", {"osp": str(osp_file(fmus, tmp_path))}, tmp_path)
    same, wall = timed_sim(fmus, setup, ordering="jacobi", sample_point="before-inputs",
                           clock=cf.libcosim_clock(cf.H))
    plain = cf.simulate(*fmus, setup, DURATION, signals=SIGNALS, ordering="jacobi",
                        sample_point="before-inputs")
    out = master.result()
    lc = out["values"]
    steps = round(DURATION / cf.H)
    assert lc.shape == (steps, len(SIGNALS))
    assert np.array_equal(out["time_ns"], np.arange(1, steps + 1) * round(cf.H * 1e9)), "not 2 kHz"
    assert np.isfinite(lc).all()
    d_same, w_same = max_diff(lc, same.values[1:])
    d_plain, w_plain = max_diff(lc, plain.values[1:])
    d_gs, w_gs = max_diff(lc, gauss_seidel.values[1:], POSITIONS)
    print(f"\n{out['version']}: {DURATION} s at 2 kHz in {master.wall:.1f} s wall (own process; "
          f"fmpy Jacobi run {wall:.1f} s), {lc.shape[0]} samples x {len(SIGNALS)} signals")
    print(f"max |libcosim - fmpy|: Jacobi, libcosim's clock {d_same:.3e} ({w_same}; "
          f"{np.sum(lc == same.values[1:])}/{lc.size} bit-identical); Jacobi, t_n = n h {d_plain:.3e} "
          f"({w_plain}); positions vs Gauss-Seidel (the Rust master) {d_gs:.3e} ({w_gs})")
    assert d_same <= TOL
    assert d_gs > 1e3 * TOL, "libcosim follows the Gauss-Seidel trajectory: not the ordering its sources show"


def test_ecos_is_a_jacobi_master_and_matches_fmpy_in_its_ordering(fmus, setup, gauss_seidel, tmp_path):
    master = Master("ecos", {"fmu_dir": str(paths.fmu_dir()), "setup": setup, "every": ECOS_EVERY}, tmp_path)
    same, wall = timed_sim(fmus, setup, ordering="jacobi", sample_point="after-inputs",
                           clock=cf.accumulating_clock(cf.H), every=ECOS_EVERY)
    plain = cf.simulate(*fmus, setup, DURATION, signals=SIGNALS, ordering="jacobi",
                        sample_point="after-inputs", every=ECOS_EVERY)
    out = master.result()
    ec = out["values"]
    steps = round(DURATION / cf.H)
    assert np.array_equal(out["steps"], np.arange(ECOS_EVERY, steps + 1, ECOS_EVERY))
    assert ec.shape == (steps // ECOS_EVERY, len(SIGNALS))
    assert np.allclose(out["time"], out["steps"] * cf.H, rtol=0, atol=1e-9), "not 2 kHz"
    assert np.isfinite(ec).all()
    d_same, w_same = max_diff(ec, same.values[1:])
    d_plain, w_plain = max_diff(ec, plain.values[1:])
    d_gs, w_gs = max_diff(ec, gauss_seidel.values[ECOS_EVERY::ECOS_EVERY], POSITIONS)
    print(f"\n{out['version']}: {DURATION} s at 2 kHz in {master.wall:.1f} s wall (own process; "
          f"fmpy Jacobi run {wall:.1f} s), {ec.shape[0]} samples (every {ECOS_EVERY}th) x {len(SIGNALS)} signals")
    print(f"max |ecos - fmpy|: Jacobi, ecos's clock {d_same:.3e} ({w_same}; "
          f"{np.sum(ec == same.values[1:])}/{ec.size} bit-identical); Jacobi, t_n = n h {d_plain:.3e} "
          f"({w_plain}); positions vs Gauss-Seidel (the Rust master) {d_gs:.3e} ({w_gs})")
    assert d_same <= TOL
    assert d_gs > 1e3 * TOL, "ecos follows the Gauss-Seidel trajectory: not the ordering its sources show"
