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
    .venv/bin/python -m tools.fmpy_rtf [--fmus build/fmus] [--scenario FILE] [--duration 10]
                                       [--variant NAME] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import pathlib
import pstats
import time

from .cftsync import scenario
from .cftsync.fmu import Fmu, Instance, four
from .cftsync.paths import FMU_FILES, SCENARIOS, fmu_dir


def load_scenario(path, duration, variant):
    """The run's settings: a variant of the scenario (default its first), cut to `duration`."""
    sc = scenario.load(path)
    if variant is None and sc.variants:
        variant = next(iter(sc.variants))
    if duration is None:
        duration = sc.duration
    return {
        "step": sc.step,
        "duration": duration,
        "record_every": sc.record_every,
        "index_joint": sc.index_joint,
        "windows": [{"from": a, "to": b} for a, b in sc.windows if a < duration],
        "setup": sc.variant(variant),
    }


def vrs(fmu, names):
    return [fmu.vars[n].valueReference for n in names]


def real_outputs(fmu):
    return vrs(fmu, fmu.real_outputs)


def build(plant, controller, sc):
    """The four instances in initialization mode; fmpy's high-level FMU2Slave API drives them."""
    h = sc["step"]
    stop = round(sc["duration"] / h) * h
    setup = sc["setup"]
    return tuple(Instance.initializing(plant if name.startswith("plant") else controller, name,
                                       setup[name], stop).slave
                 for name in ("plant1", "plant2", "controller1", "controller2"))


def run(plant, controller, instances, sc):
    """The loop of crates/cft-cosim/src/run.rs. Returns (wall s, CPU s, steps, rows)."""
    p1, p2, c1, c2 = instances
    h = sc["step"]
    steps = round(sc["duration"] / h)
    q_meas = vrs(plant, four("q_meas"))
    plant_tau = vrs(plant, four("tau"))
    controller_in = vrs(controller, four("q") + four("q_other"))
    controller_tau = vrs(controller, four("tau"))
    j = sc["index_joint"]
    idx_vrs = vrs(controller, [f"e[{j}]", f"e_sync[{j}]", f"s[{j}]"])
    outputs = {"plant": real_outputs(plant), "controller": real_outputs(controller)}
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
                row += p.getReal(outputs["plant"])
            for c in (c1, c2):
                row += c.getReal(outputs["controller"])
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
    parser.add_argument("--fmus", type=pathlib.Path, default=fmu_dir())
    parser.add_argument("--scenario", type=pathlib.Path, default=SCENARIOS / "b-adaptation.toml")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--variant", default=None)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()

    sc = load_scenario(args.scenario, args.duration, args.variant)
    plant = Fmu(args.fmus / FMU_FILES["plant"])
    controller = Fmu(args.fmus / FMU_FILES["controller"])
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
