"""The FMI 3.0 FMUs (build/fmus/fmi3/) against the FMI 2.0 pair (build/fmus/), through fmpy.

* Both FMI 3.0 FMUs pass ``fmpy validate`` (the FMI 3.0 schema and fmpy's rules) with no
  problem, and their modelDescription.xml declares every table array as one array variable.
* A 2+2 Gauss-Seidel co-simulation of scenario (b) through fmpy's ``FMU3Slave`` gives bit for
  bit the plant and controller outputs of the same run of the FMI 2.0 FMUs through
  ``FMU2Slave`` (``tools.cftsync.master.simulate``), at every sample, for both variants.
* FMU states: rolling the four FMI 3.0 instances back with fmi3GetFMUState/fmi3SetFMUState,
  or moving them into new instances with fmi3SerializeFMUState/fmi3DeserializeFMUState,
  continues the run bit for bit.

The FMI 3.0 master here makes the FMI 2.0 master's calls in the same order (see
``tools.cftsync.master``): start values by name (an FMI 2.0 element name ``x[i]`` sets element i of the
array ``x``; the other elements keep their start values), fmi3EnterInitializationMode(start 0,
stop = steps * h), exit initialization of the plants, the controllers' inputs from the plants'
``q_meas``, exit initialization of the controllers, then at t_n = n * h: plants' ``q_meas`` →
controllers' ``q``/``q_other`` → controllers' ``tau`` → plants' ``tau``, record, step all
four. An array is got or set with one call of its value reference and its dimension.
"""

from __future__ import annotations

import ctypes
import pathlib
import re
import shutil
import tempfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from tools.cftsync import fmu as cf_fmu
from tools.cftsync import master as cf_master
from tools.cftsync import paths as cf_paths
from tools.cftsync import scenario as cf_scenario


class cf:
    """The support package's pieces this file uses (the FMI 2.0 side of the comparison)."""

    H = cf_fmu.H
    INSTANCES = cf_scenario.INSTANCES
    Real4 = cf_master.Real4
    Real8 = cf_master.Real8
    fmu_dir = staticmethod(cf_paths.fmu_dir)
    load_fmus = staticmethod(cf_fmu.load_fmus)
    load_scenario = staticmethod(cf_scenario.load)
    simulate = staticmethod(cf_master.simulate)

#: The shortest stretch of scenario (b) compared (the acceptance criterion is >= 10 s).
SECONDS = 10.0
MODELS = ("cft_plant", "cft_controller")


def fmi3_dir() -> pathlib.Path:
    return cf.fmu_dir() / "fmi3"


def fmu3_path(model: str) -> pathlib.Path:
    path = fmi3_dir() / f"{model}.fmu"
    if not path.is_file():
        raise FileNotFoundError(
            f"{path} not found: build the FMUs first (cargo run -p fmu-pack --release)")
    return path


# ------------------------------------------------------------------------------ FMI 3.0 FMUs

ELEMENT = re.compile(r"^(?P<name>.+)\[(?P<index>[0-9]+)\]$")


class Fmu3:
    """An unpacked FMI 3.0 .fmu (a temporary folder, removed by close())."""

    def __init__(self, path: pathlib.Path):
        self.path = path
        self._tmp = tempfile.mkdtemp(prefix=f"cft3_{path.stem}_")
        self.directory = extract(str(path), unzipdir=self._tmp)
        self.md = read_model_description(self.directory)
        assert self.md.fmiVersion == "3.0"
        self.vars = {v.name: v for v in self.md.modelVariables}

    @staticmethod
    def size(v) -> int:
        size = 1
        for d in v.dimensions:
            size *= int(d.start)
        return size

    def element(self, fmi2_name: str):
        """(variable, 0-based element) of an FMI 2.0 scalar name: `x[i]` is element i - 1
        of the array `x`, a scalar name is itself."""
        m = ELEMENT.match(fmi2_name)
        if m and m["name"] in self.vars and self.vars[m["name"]].dimensions:
            v = self.vars[m["name"]]
            i = int(m["index"]) - 1
            if not 0 <= i < self.size(v):
                raise KeyError(f"{fmi2_name}: {v.name} has {self.size(v)} elements")
            return v, i
        if fmi2_name in self.vars and not self.vars[fmi2_name].dimensions:
            return self.vars[fmi2_name], 0
        raise KeyError(f"no variable for {fmi2_name!r} in {self.path.name}")

    def float64_outputs(self) -> list:
        return [v for v in self.md.modelVariables
                if v.causality == "output" and v.type == "Float64"]

    def output_names(self) -> list[str]:
        """The FMI 2.0 names of every Float64 output element, in modelDescription order (the
        order of tools.cftsync.fmu.Fmu.real_outputs)."""
        names = []
        for v in self.float64_outputs():
            n = self.size(v)
            names += [f"{v.name}[{i}]" for i in range(1, n + 1)] if v.dimensions else [v.name]
        return names

    def close(self):
        shutil.rmtree(self._tmp, ignore_errors=True)


def start_values(v) -> list:
    """The start values of every element, from the modelDescription."""
    text = v.start if isinstance(v.start, str) else str(v.start)
    parts = text.split()
    if v.type == "Float64":
        return [float(p) for p in parts]
    if v.type == "Int32":
        return [int(p) for p in parts]
    if v.type == "Boolean":
        return [p in ("true", "1") for p in parts]
    raise TypeError(f"{v.name}: type {v.type}")


class Instance3:
    """One FMI 3.0 instance with FMI 2.0-style start values and ctypes fast paths."""

    def __init__(self, fmu: Fmu3, name: str):
        self.fmu = fmu
        self.name = name
        self.slave = FMU3Slave(guid=fmu.md.guid, unzipDirectory=fmu.directory,
                               modelIdentifier=fmu.md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(visible=False, loggingOn=False)
        self.running = False
        self.c = self.slave.component
        self._get = self.slave.fmi3GetFloat64
        self._set = self.slave.fmi3SetFloat64
        self._step = self.slave.fmi3DoStep
        self._flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()]
        self._last = ctypes.c_double()

    def set_starts(self, values: dict):
        """Set start values given by FMI 2.0 names, with the FMI 2.0 master's type rules; the
        elements of one array are set together (the others at their start values)."""
        arrays: dict[str, list] = {}
        for key, value in values.items():
            v, i = self.fmu.element(key)
            bad = TypeError(f"{self.name}: {key!r} is {v.type}, the scenario gives {value!r}")
            if v.type == "Float64" and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise bad
            if v.type == "Int32" and (isinstance(value, bool) or not isinstance(value, int)):
                raise bad
            if v.type == "Boolean" and not isinstance(value, bool):
                raise bad
            current = arrays.setdefault(v.name, start_values(v))
            current[i] = float(value) if v.type == "Float64" else value
        for name, current in arrays.items():
            v = self.fmu.vars[name]
            setter = {"Float64": self.slave.setFloat64, "Int32": self.slave.setInt32,
                      "Boolean": self.slave.setBoolean}[v.type]
            setter([v.valueReference], current)

    def vrs(self, names: list[str]):
        """Value references of whole Float64 variables and their total number of values."""
        refs, n = [], 0
        for name in names:
            v = self.fmu.vars[name]
            assert v.type == "Float64", name
            refs.append(v.valueReference)
            n += Fmu3.size(v)
        return (ctypes.c_uint32 * len(refs))(*refs), len(refs), n

    def get(self, vrs, values):
        self._get(self.c, vrs[0], vrs[1], values, vrs[2])

    def set(self, vrs, values):
        self._set(self.c, vrs[0], vrs[1], values, vrs[2])

    def step(self, t: float, h: float):
        e, term, early = self._flags
        self._step(self.c, t, h, True, ctypes.byref(e), ctypes.byref(term), ctypes.byref(early),
                   ctypes.byref(self._last))
        assert not (e.value or term.value or early.value), (self.name, t)

    def exit_initialization(self):
        self.slave.exitInitializationMode()
        self.running = True

    def close(self):
        if self.running:
            try:
                self.slave.terminate()
            except Exception:
                pass
        self.slave.freeInstance()


class System3:
    """The four FMI 3.0 instances of the 2+2 system, initialized as the FMI 2.0 master does."""

    def __init__(self, plant: Fmu3, controller: Fmu3, setup: dict[str, dict], steps: int,
                 h: float = cf.H, initialize: bool = True):
        self.h = h
        self.steps = steps
        self.insts = {}
        for name in cf.INSTANCES:
            self.insts[name] = Instance3(plant if name.startswith("plant") else controller, name)
        p1 = self.insts["plant1"]
        c1 = self.insts["controller1"]
        self.q_meas = p1.vrs(["q_meas"])
        self.plant_tau = p1.vrs(["tau"])
        self.ctrl_in = c1.vrs(["q", "q_other"])
        self.ctrl_tau = c1.vrs(["tau"])
        self.inputs = [cf.Real8(), cf.Real8()]
        self.own = [cf.Real4.from_buffer(self.inputs[0]), cf.Real4.from_buffer(self.inputs[1])]
        self.other = [cf.Real4.from_buffer(self.inputs[0], 32),
                      cf.Real4.from_buffer(self.inputs[1], 32)]
        self.tau = [cf.Real4(), cf.Real4()]
        self.readers = []
        for name, inst in self.insts.items():
            outs = [v.name for v in inst.fmu.float64_outputs()]
            vrs = inst.vrs(outs)
            buf = (ctypes.c_double * vrs[2])()
            self.readers.append((name, inst, vrs, buf, inst.fmu.output_names()))
        if initialize:
            for name, inst in self.insts.items():
                inst.set_starts(setup.get(name, {}))
                inst.slave.enterInitializationMode(startTime=0.0, stopTime=steps * h)
            self._exchange_initial()

    def _exchange_initial(self):
        p1, p2, c1, c2 = (self.insts[n] for n in cf.INSTANCES)
        p1.exit_initialization()
        p2.exit_initialization()
        p1.get(self.q_meas, self.own[0])
        p2.get(self.q_meas, self.own[1])
        ctypes.memmove(self.other[0], self.own[1], 32)
        ctypes.memmove(self.other[1], self.own[0], 32)
        c1.set(self.ctrl_in, self.inputs[0])
        c2.set(self.ctrl_in, self.inputs[1])
        c1.exit_initialization()
        c2.exit_initialization()

    def signal_names(self) -> list[str]:
        return [f"{name}.{n}" for name, _, _, _, names in self.readers for n in names]

    def run(self, n_from: int, n_to: int) -> np.ndarray:
        """Samples n_from .. n_to (the exchange, then the record, then — except at n_to — the
        step), as rows of every output element of every instance."""
        p1, p2, c1, c2 = (self.insts[n] for n in cf.INSTANCES)
        order = (p1, p2, c1, c2)
        rows = []
        for n in range(n_from, n_to + 1):
            t = n * self.h
            p1.get(self.q_meas, self.own[0])
            p2.get(self.q_meas, self.own[1])
            ctypes.memmove(self.other[0], self.own[1], 32)
            ctypes.memmove(self.other[1], self.own[0], 32)
            c1.set(self.ctrl_in, self.inputs[0])
            c2.set(self.ctrl_in, self.inputs[1])
            c1.get(self.ctrl_tau, self.tau[0])
            c2.get(self.ctrl_tau, self.tau[1])
            p1.set(self.plant_tau, self.tau[0])
            p2.set(self.plant_tau, self.tau[1])
            row = []
            for _, inst, vrs, buf, _ in self.readers:
                inst.get(vrs, buf)
                row.extend(buf)
            rows.append(row)
            if n == n_to:
                break
            for inst in order:
                inst.step(t, self.h)
        return np.array(rows)

    def close(self):
        for inst in self.insts.values():
            inst.close()


# ------------------------------------------------------------------------------ fixtures


@pytest.fixture(scope="module")
def fmus2():
    plant, controller = cf.load_fmus()
    yield plant, controller
    plant.close()
    controller.close()


@pytest.fixture(scope="module")
def fmus3():
    plant, controller = Fmu3(fmu3_path("cft_plant")), Fmu3(fmu3_path("cft_controller"))
    yield plant, controller
    plant.close()
    controller.close()


@pytest.fixture(scope="module")
def scenario_b():
    return cf.load_scenario("b-adaptation")


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


# ------------------------------------------------------------------------------ the tests


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validate_reports_no_problem_for_the_fmi3_fmu(model):
    problems = validate_fmu(str(fmu3_path(model)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("model", MODELS)
def test_joint_vectors_are_fmi3_arrays_with_the_fmi2_elements_as_elements(model, fmus2, fmus3):
    plant2, controller2 = fmus2
    fmu2 = plant2 if model == "cft_plant" else controller2
    fmu3 = fmus3[0] if model == "cft_plant" else fmus3[1]
    assert fmu3.vars["time"].causality == "independent"
    # Every FMI 2.0 scalar is exactly one element of one FMI 3.0 variable, with the same
    # start value and the same causality.
    covered = set()
    for v2 in fmu2.md.modelVariables:
        v3, i = fmu3.element(v2.name)
        covered.add((v3.name, i))
        assert v3.causality == v2.causality, v2.name
        if v2.start is not None:
            s3 = start_values(v3)[i]
            s2 = {"Real": float, "Integer": int,
                  "Boolean": lambda s: s in ("true", "1", True)}[v2.type](v2.start)
            assert s3 == s2, v2.name
    total = sum(Fmu3.size(v) for v in fmu3.md.modelVariables if v.name != "time")
    assert len(covered) == total == len(fmu2.md.modelVariables)
    assert Fmu3.size(fmu3.vars["tau"]) == 4 and len(fmu3.vars["tau"].dimensions) == 1
    assert fmu3.md.coSimulation.canGetAndSetFMUstate
    assert fmu3.md.coSimulation.canSerializeFMUstate


@pytest.mark.parametrize("variant", ["non-adaptive", "adaptive"])
def test_fmi3_pair_equals_the_fmi2_pair_bit_for_bit_over_scenario_b(variant, fmus2, fmus3,
                                                                      scenario_b):
    setup = scenario_b.variant(variant)
    steps = round(SECONDS / cf.H)
    rec2 = cf.simulate(*fmus2, setup, SECONDS)
    system = System3(*fmus3, setup, steps)
    try:
        values3 = system.run(0, steps)
        names3 = system.signal_names()
    finally:
        system.close()
    assert names3 == rec2.names, "the same output elements in the same order"
    assert values3.shape == rec2.values.shape == (steps + 1, len(rec2.names))
    assert np.isfinite(values3).all()
    differ = np.nonzero((bits(values3) != bits(rec2.values)).any(axis=0))[0]
    worst = float(np.max(np.abs(values3 - rec2.values))) if len(differ) else 0.0
    assert len(differ) == 0, (
        f"{len(differ)} of {len(names3)} columns differ, e.g. {[names3[j] for j in differ[:5]]}, "
        f"max |difference| {worst:e}")
    # The run does something: the robots move and the controller adapts.
    q1 = rec2["plant1.q[1]"]
    assert np.ptp(q1) > 1e-3


def test_fmu_state_rollback_and_serialized_restart_continue_bit_for_bit(fmus3, scenario_b):
    setup = scenario_b.variant("adaptive")
    steps = round(SECONDS / cf.H)
    half = steps // 2
    reference = System3(*fmus3, setup, steps)
    try:
        straight = reference.run(0, steps)
    finally:
        reference.close()

    system = System3(*fmus3, setup, steps)
    fresh = None
    try:
        system.run(0, half)
        # Roll back: save at t_half, run on 1 s, restore, run again.
        saved = {n: i.slave.getFMUState() for n, i in system.insts.items()}
        ahead = system.run(half, half + 2000)
        for n, inst in system.insts.items():
            inst.slave.setFMUState(saved[n])
        again = system.run(half, half + 2000)
        assert np.array_equal(bits(ahead), bits(again))
        # Serialize at t_half, move into new instances, run to the end.
        for n, inst in system.insts.items():
            inst.slave.setFMUState(saved[n])
        blobs = {n: inst.slave.serializeFMUState(saved[n]) for n, inst in system.insts.items()}
        for n, inst in system.insts.items():
            inst.slave.freeFMUState(saved[n])
        fresh = System3(*fmus3, setup, steps, initialize=False)
        for n, inst in fresh.insts.items():
            state = inst.slave.deserializeFMUState(blobs[n])
            inst.slave.setFMUState(state)
            inst.slave.freeFMUState(state)
            inst.running = True
        moved = fresh.run(half, steps)
    finally:
        system.close()
        if fresh is not None:
            fresh.close()
    assert np.array_equal(bits(again), bits(straight[half:half + 2001]))
    assert np.array_equal(bits(moved), bits(straight[half:]))
