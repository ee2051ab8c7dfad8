"""Accuracy against cost of the plant FMU's integrator tolerance.

Repeats the accuracy test of tests/python/test_plant_accuracy.py (both robots, 2 s of the
PD set-point response at 2 kHz, gains of eqs. 4.3/4.4, against the independent reference of
tools/cftsync/reference.py integrated with DOP853 at rtol = atol = 1e-12) for several plant tolerances
rel_tol = abs_tol, and reports for each the largest |q error| and |qd error| over the run and
the right-hand-side evaluations per communication step (mean and largest). The reference
trajectory does not depend on the FMU's tolerance, so it is computed once per robot.

The plant's accuracy contract is max |q error| <= 1e-8.

Usage (from the repository root, with the FMUs packaged):
    .venv/bin/python -m tools.plant_tolerance_sweep [--fmus build/fmus]
        [--tolerances 1e-5,1e-6,1e-7,1e-8,1e-9] [--duration 2]
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

from .cftsync import reference as ref
from .cftsync.fmu import H, Fmu, Plant
from .cftsync.paths import FMU_FILES, fmu_dir
from .cftsync.reference import SETPOINT_STEP
from .cftsync.reference import pd_controller as controller


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmus", type=pathlib.Path, default=fmu_dir())
    parser.add_argument("--tolerances", default="1e-5,1e-6,1e-7,1e-8,1e-9")
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--integrator", type=int, default=None,
                        help="the plant's integrator parameter (1: Dormand-Prince 5(4), 2: Bogacki-Shampine 3(2))")
    args = parser.parse_args()
    tolerances = [float(x) for x in args.tolerances.split(",")]

    unpacked = Fmu(args.fmus / FMU_FILES["plant"])
    n = round(args.duration / H)
    print(f"{args.duration} s of the PD response, {n} steps of {H} s; reference DOP853 rtol = atol = 1e-12")
    print("| robot | rel_tol = abs_tol | max abs q error | max abs qd error | RHS evaluations per step (mean / max) | FMU CPU s |")
    print("|---|---|---|---|---|---|")
    for robot in (1, 2):
        probe = Plant(unpacked, "probe", robot)
        model = ref.CftReference(robot, probe.reals("armature_used"))
        probe.close()
        started = time.time()
        x_ref = np.concatenate([ref.table_4_1_start(), np.zeros(4)])
        tau_of = controller(model, x_ref[:4] + SETPOINT_STEP)
        reference = [x_ref]
        for _ in range(n):
            x_ref = model.step(x_ref, tau_of(x_ref), H)
            reference.append(x_ref)
        print(f"(robot {robot}: reference computed in {time.time() - started:.0f} s)", file=sys.stderr)
        for tol in tolerances:
            plant = Plant(unpacked, f"sweep{robot}", robot, {"rel_tol": tol, "abs_tol": tol,
                                                            **({"integrator": args.integrator} if args.integrator else {})})
            try:
                x = plant.state()
                worst_q = worst_qd = 0.0
                evaluations = []
                cpu = 0.0
                for k in range(n):
                    tau = tau_of(x)
                    c0 = time.process_time()
                    plant.step(tau)
                    cpu += time.process_time() - c0
                    x = plant.state()
                    evaluations.append(plant.integer("rhs_evaluations"))
                    worst_q = max(worst_q, float(np.max(np.abs(x[:4] - reference[k + 1][:4]))))
                    worst_qd = max(worst_qd, float(np.max(np.abs(x[4:] - reference[k + 1][4:]))))
                print(f"| {robot} | {tol:.0e} | {worst_q:.2e} | {worst_qd:.2e} | "
                      f"{np.mean(evaluations):.2f} / {max(evaluations)} | {cpu:.2f} |")
            finally:
                plant.close()


if __name__ == "__main__":
    main()
