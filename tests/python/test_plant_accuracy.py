"""Accuracy of the plant FMU (cft_plant.fmu) against an independent reference integration.

The reference (tools/cftsync/reference.py) is the same model written independently in sympy and
integrated with scipy's DOP853 at rtol = atol = 1e-12 within every 0.5 ms sample. Both plants
are closed in the same discrete controller (PD with gravity compensation at 2 kHz, gains of
eqs. 4.3/4.4, acting on the true state), because replaying a recorded torque sequence
open-loop is ill-conditioned. The FMU runs at its default tolerance.

The FMU is taken from $CFT_FMU_DIR/cft_plant.fmu (default: build/fmus of the repository;
relative paths from the repository root).
"""

from __future__ import annotations

import numpy as np
import pytest

from tools.cftsync import reference as ref
from tools.cftsync.fmu import H, Plant
from tools.cftsync.reference import SETPOINT_STEP
from tools.cftsync.reference import pd_controller as controller

ACCURACY = 1e-8


@pytest.fixture(scope="module")
def unpacked(fmus):
    """The plant FMU, unpacked."""
    return fmus[0]


def test_reference_model_is_a_faithful_transcription():
    """Preconditions of the comparison: the printed, repaired C*qd of Appendix A equals the
    Christoffel C*qd of the typed M, the printed g equals grad P, and the Table 4.1 start
    reproduces Table 4.1 through eq. 4.1."""
    rng = np.random.default_rng(2004)
    for robot in (1, 2):
        model = ref.CftReference(robot, [0.0, 0.0, 0.0, 0.0])
        for _ in range(20):
            q, qd = rng.uniform(-2, 2, 4), rng.uniform(-2, 2, 4)
            christoffel = model.coriolis_times_qd(q, qd)
            printed = model.printed_coriolis_times_qd(q, qd)
            assert np.max(np.abs(christoffel - printed)) <= 1e-12 * np.max(np.abs(christoffel))
            assert np.max(np.abs(model.gravity(q) - model.printed_gravity(q))) <= 1e-12
            m = model.mass_matrix(q)
            assert np.array_equal(m, m.T)
    x0 = ref.forward_kinematics(ref.table_4_1_start())
    assert np.max(np.abs(x0 - ref.TABLE_4_1_X0)) < 1e-14


@pytest.mark.parametrize("robot", [1, 2])
def test_fmu_starts_at_the_table_4_1_start_with_the_reference_energy(unpacked, robot):
    plant = Plant(unpacked, f"start{robot}", robot)
    try:
        q0 = ref.table_4_1_start()
        assert np.max(np.abs(plant.reals("q") - q0)) < 1e-12
        assert np.all(plant.reals("qd") == 0.0)
        assert np.max(np.abs(plant.reals("x_c") - ref.TABLE_4_1_X0)) < 1e-12
        model = ref.CftReference(robot, plant.reals("armature_used"))
        energy = model.energy(q0, np.zeros(4))
        assert abs(plant.real("energy") - energy) <= 1e-12 * abs(energy)
        min_eig = np.linalg.eigvalsh(model.mass_matrix(q0))[0]
        assert abs(plant.real("min_eig_M") - min_eig) <= 1e-10 * abs(min_eig)
    finally:
        plant.close()


@pytest.mark.parametrize("robot", [1, 2])
def test_closed_loop_pd_response_matches_the_reference_to_1e_8(unpacked, robot):
    plant = Plant(unpacked, f"closed{robot}", robot)
    try:
        model = ref.CftReference(robot, plant.reals("armature_used"))
        x_ref = np.concatenate([ref.table_4_1_start(), np.zeros(4)])
        tau_of = controller(model, x_ref[:4] + SETPOINT_STEP)
        x_fmu = plant.state()
        worst_q = worst_qd = 0.0
        evaluations = []
        n = round(2.0 / H)
        for _ in range(n):
            plant.step(tau_of(x_fmu))
            x_ref = model.step(x_ref, tau_of(x_ref), H)
            x_fmu = plant.state()
            evaluations.append(plant.integer("rhs_evaluations"))
            worst_q = max(worst_q, np.max(np.abs(x_fmu[:4] - x_ref[:4])))
            worst_qd = max(worst_qd, np.max(np.abs(x_fmu[4:] - x_ref[4:])))
        travel = np.max(np.abs(x_ref[:4] - ref.table_4_1_start()))
        print(f"\nrobot {robot}: max |q error| = {worst_q:.3e}, max |qd error| = {worst_qd:.3e} "
              f"over {n} steps; RHS evaluations per step: mean {np.mean(evaluations):.1f}, "
              f"max {max(evaluations)}; joint travel {travel:.3g}")
        assert travel > 5e-3, "the set-point step moved the arm"
        assert worst_q <= ACCURACY
    finally:
        plant.close()


def test_two_robots_in_one_process_respond_as_their_parameters_say(unpacked):
    """Two instances of one FMU file, robot 1 and robot 2, driven by the same torques for
    0.1 s, each agree with the reference of its own Table B.1 column, and differ."""
    plants = {robot: Plant(unpacked, f"pair{robot}", robot) for robot in (1, 2)}
    try:
        q0 = ref.table_4_1_start()
        # Robot 1's gravity torque, and a push on every joint: the same for both.
        tau = ref.CftReference(1, plants[1].reals("armature_used")).gravity(q0) \
            + np.array([30.0, 1.0, 0.5, -0.5])
        final = {}
        for robot, plant in plants.items():
            model = ref.CftReference(robot, plant.reals("armature_used"))
            x = np.concatenate([q0, np.zeros(4)])
            for _ in range(round(0.1 / H)):
                x = model.step(x, tau, H)
            final[robot] = x
        for _ in range(round(0.1 / H)):
            for plant in plants.values():
                plant.step(tau)
        for robot, plant in plants.items():
            error = np.max(np.abs(plant.reals("q") - final[robot][:4]))
            travel = np.abs(final[robot][:4] - q0)
            print(f"\nrobot {robot}: |q - reference| after 0.1 s = {error:.3e}, travel {travel}")
            assert error <= ACCURACY
            assert np.min(travel) > 1e-6, "every joint moved"
        difference = np.max(np.abs(plants[1].reals("q") - plants[2].reals("q")))
        assert difference > 1e3 * ACCURACY, difference
    finally:
        for plant in plants.values():
            plant.close()
