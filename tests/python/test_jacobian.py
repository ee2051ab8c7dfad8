"""The plant's exact Jacobians (crates/fmu-plant, module `ode`: forward-mode automatic
differentiation through the Rust dynamics) against the independent sympy model of
tools/cftsync/reference.py, differentiated symbolically (sympy `diff` of M, C*qd, g, f,
the energies and eq. 4.1; CftReference.linearisation, .output_jacobian).

The Rust side is the example `jacobian` of fmu-plant (`cargo run --release -p fmu-plant
--example jacobian`; `cargo test --workspace --release` in scripts/test.sh builds it first,
so the run here only starts it). Both sides are exact, so they agree to rounding: the
tolerance is 1e-8 of each column (A, B) or row (outputs) in the maximum norm, which leaves
room for the conditioning of M(q) (its smallest eigenvalue is about 1e-2 of its largest).
"""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np
import pytest

from tools.cftsync import paths
from tools.cftsync import reference as ref

TOLERANCE = 1e-8


def _rust_jacobians(points):
    """The example's JSON answer for each line of `points`."""
    lines = "\n".join(" ".join(repr(float(v)) for v in p) for p in points) + "\n"
    run = subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "fmu-plant", "--example", "jacobian"],
        cwd=paths.REPO, input=lines, capture_output=True, text=True, env=os.environ,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    answers = [json.loads(line) for line in run.stdout.splitlines()]
    assert len(answers) == len(points)
    return answers


def _points():
    """(robot, armature, x, tau): both robots, their default armature (-1) and none, random
    states where M(q) is positive definite with a margin, velocities near zero included."""
    rng = np.random.default_rng(2004)
    points = []
    for robot in (1, 2):
        for armature in ([-1.0] * 4, [0.0] * 4):
            found = 0
            while found < 4:
                q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-3, 3), rng.uniform(-1.2, 0.2),
                              rng.uniform(-1.5, 1.5)])
                qd = rng.uniform(-1, 1, 4) * (1e-2 if found == 0 else 1.0)
                tau = rng.uniform(-20, 20, 4)
                arm = [0.0] * 4 if armature[0] == 0.0 else _default_armature(robot)
                if np.linalg.eigvalsh(ref.CftReference(robot, arm).mass_matrix(q))[0] < 0.05:
                    continue
                points.append([robot, *armature, *q, *qd, *tau])
                found += 1
    return points


def _default_armature(robot):
    """The armature the Rust side uses by default (it reports it: `armature` of the answer)."""
    answer = _rust_jacobians([[robot, -1, -1, -1, -1, 0, 0, -0.2, -1.2, 0, 0, 0, 0, 0, 0, 0, 0]])
    return answer[0]["armature"]


@pytest.fixture(scope="module")
def compared():
    points = _points()
    return points, _rust_jacobians(points)


def _column_error(exact, other):
    """max over columns of |exact - other|_inf / |exact|_inf (columns that are zero: absolute)."""
    worst = 0.0
    for j in range(exact.shape[1]):
        size = np.max(np.abs(exact[:, j]))
        err = np.max(np.abs(exact[:, j] - other[:, j]))
        worst = max(worst, err / size if size > 0 else err)
    return worst


def test_state_and_input_jacobians_equal_the_symbolic_derivatives_of_the_sympy_model(compared):
    points, answers = compared
    worst_a = worst_b = 0.0
    for p, answer in zip(points, answers):
        assert "error" not in answer, answer
        robot, x, tau = int(p[0]), np.array(p[5:13]), np.array(p[13:17])
        model = ref.CftReference(robot, answer["armature"])
        a, b = model.linearisation(x, tau)
        f = np.concatenate([x[4:], model.acceleration(x[:4], x[4:], tau)])
        assert np.max(np.abs(np.array(answer["f"]) - f)) <= TOLERANCE * np.max(np.abs(f))
        worst_a = max(worst_a, _column_error(a, np.array(answer["a"])))
        worst_b = max(worst_b, _column_error(b, np.array(answer["b"])))
    print(f"max column error against sympy: A {worst_a:.2e}, B {worst_b:.2e}")
    assert worst_a <= TOLERANCE and worst_b <= TOLERANCE


def test_output_jacobian_equals_the_symbolic_derivatives_of_the_sympy_model(compared):
    points, answers = compared
    worst = 0.0
    for p, answer in zip(points, answers):
        model = ref.CftReference(int(p[0]), answer["armature"])
        c = model.output_jacobian(np.array(p[5:13]))
        # Row by row (the rows mix m, rad and J).
        worst = max(worst, _column_error(c.T, np.array(answer["c"]).T))
    print(f"max row error of the output Jacobian against sympy: {worst:.2e}")
    assert worst <= TOLERANCE
