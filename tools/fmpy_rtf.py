#!/usr/bin/env python3
"""Real-time factor of the 2+2 co-simulation with fmpy as the master.

Runs one scenario (default scenarios/b-adaptation.toml, its first variant) with the packaged
cft_plant.fmu and cft_controller.fmu through fmpy's FMU2Slave, Gauss-Seidel with exactly
the call sequence of the Rust master (crates/cft-cosim/src/run.rs): read both plants' q_meas,
set each controller's q and q_other, read its tau and set it on its plant, read the error
index signals when the scenario has windows, record every Real output every record_every
samples, step the plants, then the controllers. fmi2Instantiate gets loggingOn = false, as
in the Rust master.

Prints the simulated seconds per wall second and per CPU second. With --profile the loop
runs under cProfile (standard library) and the report splits the time into fmpy's `_call`
(the ctypes call into the FMUs plus argument conversion: an upper bound of the time spent
inside the FMUs), fmpy's wrappers (getReal/setReal/doStep building ctypes arrays) and this
script's loop; profiling slows the Python side, so the real-time factor is from a separate,
unprofiled run. For the share measured directly (samples in the FMUs' shared libraries), run
the script under `perf record -e cpu-clock` and `perf report --sort dso`
(docs/performance.md).

Usage (the project venv has fmpy):
    .venv/bin/python tools/fmpy_rtf.py [--fmus build/fmus] [--scenario FILE] [--duration 10]
                                       [--variant NAME] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import pathlib
import pstats
import shutil
import tempfile
import time
import tomllib

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

REPO = pathlib.Path(__file__).resolve().parents[1]


def load_scenario(path, duration, variant):
    sc = tomllib.loads(pathlib.Path(path).read_text())
    setup = {k: dict(sc.get(k, {})) for k in ("plant1", "plant2", "controller1", "controller2")}
    variants = sc.get("variant", [])
    if variants:
        chosen = next((v for v in variants if v["name"] == variant), None) if variant else variants[0]
        if chosen is None:
            raise SystemExit(f"no variant {variant!r} in {path}")
        for k in setup:
            setup[k].update(chosen.get(k, {}))
    if duration is None:
        duration = sc["duration"]
    windows = [w for w in sc.get("window", []) if w["from"] < duration]
    return {
        "step": sc.get("step", 5e-4),
        "duration": duration,
        "record_every": sc.get("record_every", 20),
        "index_joint": sc.get("index_joint", 1),
        "windows": windows,
        "setup": setup,
    }


class Fmu:
    """One unpacked FMU: its model description and a name -> (type, vr) map."""

    def __init__(self, path):
        self.tmp = tempfile.mkdtemp(prefix="fmpy_rtf_")
        self.dir = extract(str(path), unzipdir=self.tmp)
        self.md = read_model_description(self.dir)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.real_outputs = [v.valueReference for v in self.md.modelVariables
                             if v.causality == "output" and v.type == "Real"]

    def instance(self, name, params, stop):
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate(loggingOn=False)
        for key, value in params.items():
            v = self.vars[key]
            if v.type == "Real":
                s.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                s.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                s.setBoolean([v.valueReference], [bool(value)])
            else:
                raise SystemExit(f"{name}: cannot set {key} of type {v.type}")
        s.setupExperiment(startTime=0.0, stopTime=stop)
        s.enterInitializationMode()
        return s

    def vrs(self, names):
        return [self.vars[n].valueReference for n in names]

    def close(self):
        shutil.rmtree(self.tmp, ignore_errors=True)


def names(base):
    return [f"{base}[{i}]" for i in range(1, 5)]


def build(plant, controller, sc):
    h = sc["step"]
    steps = round(sc["duration"] / h)
    stop = steps * h
    setup = sc["setup"]
    p1 = plant.instance("plant1", setup["plant1"], stop)
    p2 = plant.instance("plant2", setup["plant2"], stop)
    c1 = controller.instance("controller1", setup["controller1"], stop)
    c2 = controller.instance("controller2", setup["controller2"], stop)
    return p1, p2, c1, c2


def run(plant, controller, instances, sc):
    """The loop of crates/cft-cosim/src/run.rs. Returns (wall s, CPU s, steps, rows)."""
    p1, p2, c1, c2 = instances
    h = sc["step"]
    steps = round(sc["duration"] / h)
    q_meas = plant.vrs(names("q_meas"))
    plant_tau = plant.vrs(names("tau"))
    controller_in = controller.vrs(names("q") + names("q_other"))
    controller_tau = controller.vrs(names("tau"))
    j = sc["index_joint"]
    idx_vrs = controller.vrs([f"e[{j}]", f"e_sync[{j}]", f"s[{j}]"])
    windows = sc["windows"]
    sums = [[0.0] * 5 for _ in windows]
    record_every = sc["record_every"]
    rows = []

    p1.exitInitializationMode()
    p2.exitInitializationMode()
    q1 = p1.getReal(q_meas)
    q2 = p2.getReal(q_meas)
    c1.setReal(controller_in, q1 + q2)
    c2.setReal(controller_in, q2 + q1)
    c1.exitInitializationMode()
    c2.exitInitializationMode()

    wall0, cpu0 = time.perf_counter(), time.process_time()
    for n in range(steps + 1):
        t = n * h
        q1 = p1.getReal(q_meas)
        q2 = p2.getReal(q_meas)
        c1.setReal(controller_in, q1 + q2)
        c2.setReal(controller_in, q2 + q1)
        p1.setReal(plant_tau, c1.getReal(controller_tau))
        p2.setReal(plant_tau, c2.getReal(controller_tau))
        if windows:
            i1 = c1.getReal(idx_vrs)
            i2 = c2.getReal(idx_vrs)
            sample = (i1[0], i2[0], i2[1], i1[2], i2[2])
            for w, s in zip(windows, sums):
                if w["from"] <= t < w["to"]:
                    for k, e in enumerate(sample):
                        s[k] += e * e * h
        if n % record_every == 0 or n == steps:
            row = [t]
            for p in (p1, p2):
                row += p.getReal(plant.real_outputs)
            for c in (c1, c2):
                row += c.getReal(controller.real_outputs)
            rows.append(row)
        if n == steps:
            break
        for s in (p1, p2, c1, c2):
            s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    for s in instances:
        s.terminate()
        s.freeInstance()
    return wall, cpu, steps, rows


def profile_report(profiler, total):
    stats = pstats.Stats(profiler)
    groups = {"fmpy _call (ctypes call into the FMUs + conversion)": 0.0,
              "fmpy wrappers (getReal/setReal/doStep/fmi2*)": 0.0,
              "this loop (run)": 0.0, "other": 0.0}
    rows = []
    for (filename, _, func), (_, ncalls, tottime, _, _) in stats.stats.items():
        rows.append((tottime, ncalls, f"{pathlib.Path(filename).name}:{func}"))
        in_fmpy = pathlib.Path(filename).parent.name == "fmpy"
        if func == "run" and filename.endswith("fmpy_rtf.py"):
            groups["this loop (run)"] += tottime
        elif func == "_call" and in_fmpy:
            groups["fmpy _call (ctypes call into the FMUs + conversion)"] += tottime
        elif in_fmpy:
            groups["fmpy wrappers (getReal/setReal/doStep/fmi2*)"] += tottime
        else:
            groups["other"] += tottime
    print(f"\ncProfile (CPU-time timer), {total:.2f} CPU s profiled; tottime by group:")
    accounted = sum(groups.values())
    for name, t in groups.items():
        print(f"  {name:55s} {t:7.3f} s  {100 * t / accounted:5.1f} %")
    print("top functions by tottime:")
    for tottime, ncalls, name in sorted(rows, reverse=True)[:12]:
        print(f"  {tottime:7.3f} s  {ncalls:9d} calls  {name}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmus", type=pathlib.Path, default=REPO / "build" / "fmus")
    parser.add_argument("--scenario", type=pathlib.Path, default=REPO / "scenarios" / "b-adaptation.toml")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--variant", default=None)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()

    sc = load_scenario(args.scenario, args.duration, args.variant)
    plant = Fmu(args.fmus / "cft_plant.fmu")
    controller = Fmu(args.fmus / "cft_controller.fmu")
    try:
        wall, cpu, steps, rows = run(plant, controller, build(plant, controller, sc), sc)
        simulated = steps * sc["step"]
        print(f"fmpy master: {steps} steps ({simulated:g} s simulated) in {wall:.2f} s wall, "
              f"{cpu:.2f} s CPU: real-time factor {simulated / wall:.2f} (wall), "
              f"{simulated / cpu:.2f} (CPU); {1e6 * cpu / steps:.1f} CPU µs per step")
        if args.profile:
            instances = build(plant, controller, sc)
            profiler = cProfile.Profile(time.process_time)
            started = time.process_time()
            profiler.enable()
            run(plant, controller, instances, sc)
            profiler.disable()
            profile_report(profiler, time.process_time() - started)
    finally:
        plant.close()
        controller.close()


if __name__ == "__main__":
    main()
