"""An independent reference model of the CFT robot, for the plant FMU's accuracy test
(tests/python/test_plant_accuracy.py) and the code generator tools/dynamics_codegen.py.

Written from the report (Appendix A, Table B.1, eq. 2.3, eq. 4.1, Table 4.1) and the
project's record of its OCR defects (crates/cft-model/docs/repairs.md), without looking at
the Rust code:

* M(q): the ten entries of Appendix A typed as sympy expressions, with the plain
  repairs R1-R4, R8 and the physics corrections P1 (M22 sign) and P3 (M34 tail); a constant
  diagonal armature (reflected rotor inertia) is added.
* C(q, qd): derived from M by Christoffel symbols (symbolically). The printed, repaired C of
  Appendix A (R5-R7, P2) is typed too, only as a transcription check of M (C*qd must agree).
* g(q): the gradient of the potential P(q) of docs/repairs.md; the printed g is kept as a check.
* f(qd): eq. 2.3 / Appendix A in tanh form (R9: 1 - 2/(1+e^{2wx}) = tanh(wx)), with B_v*qd (R10).

Joint order everywhere: q = [q1, q2, q4, q5] (m, rad, rad, rad).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

# Table 2.1 dimensions [m] and gravity.
L4, L5, L6, D6 = 0.05, 0.35, 0.30, 0.04
D20 = 0.0916  # d_{2,0'}
DS = 0.185  # d_s
GRAVITY = 9.81

# Table B.1, theta_1 .. theta_32, robot 1 and robot 2.
TABLE_B1 = {
    1: [
        147.0161, 2.1448, -0.6363, 0.5931, 0.1701, -0.0561, 0.8392, 1.9397, -0.1428, 1.7807,
        0.1498, 4.4844, 83.2946, 11.2104, 16.6527, 13.6684, -72.6918, -32.9333, 5.2337,
        -3.0435, -85.4138, -42.4819, -4.3254, 5.5640, 149.9624, 142.7894, 8.6392, 27.6979,
        -100.2648, -142.2786, -1.8278, 12.0224,
    ],
    2: [
        121.3049, 0.3107, 4.1955, 1.7453, 0.8316, 0.8687, 0.8105, 1.6721, -0.1879, 1.7850,
        0.8759, 4.1328, 97.2600, 9.0999, 11.6257, 9.6257, -54.9912, 18.4710, -3.5232,
        -5.8564, -46.5915, 11.1605, 2.2684, 8.2304, 150.3190, 136.8945, -35.3699, 36.0641,
        -98.9881, -170.4702, -89.3236, 16.2942,
    ],
}

# Table 4.1: initial positions and amplitudes of the desired trajectory x_c (eq. 4.1).
TABLE_4_1_X0 = [-0.1343, 0.2766, 2.4, -0.265]
TABLE_4_1_AMPLITUDE = [0.08, 0.1, 0.9420, 0.1]

# Gains of eqs. 4.3 and 4.4.
KP = np.diag([1000.0, 1000.0, 12000.0, 12000.0])
KD = np.diag([60.0, 30.0, 300.0, 300.0])


def _symbols():
    q = sp.symbols("q1 q2 q4 q5")
    qd = sp.symbols("qd1 qd2 qd4 qd5")
    th = sp.symbols("th1:33")  # th[0] = theta_1
    arm = sp.symbols("a1:5")
    return q, qd, th, arm


def _mass_matrix_appendix_a(q, th):
    """The ten entries of M of Appendix A (repaired), without armature."""
    _, q2, q4, q5 = q
    t = (None,) + tuple(th)  # t[i] = theta_i, 1-based like the report
    d, d6 = sp.Float(D20), sp.Float(D6)
    l4, l5, l6 = sp.Float(L4), sp.Float(L5), sp.Float(L6)
    h = sp.Rational(1, 2)
    sin, cos = sp.sin, sp.cos

    m11 = t[1] + t[11] + t[12]
    m12 = (
        (-t[12] * d - t[11] * d - t[3]) * sin(q2) + (t[2] + d6 * t[11]) * cos(q2)
        + h * ((l4 - l5) * (t[12] + t[11]) - t[9]) * (cos(q5 + q2 + q4) - cos(q5 - q2 + q4))
        + h * (t[7] + t[5] + t[12] * l6) * (cos(-q2 + q4) - cos(q2 + q4))  # R1: once
        + h * (t[8] + t[6]) * (sin(q2 + q4) - sin(-q2 + q4))
        + h * (-sin(q5 - q2 + q4) + sin(q5 + q2 + q4)) * t[10]
    )
    m13 = (
        h * (-t[5] - t[7] - t[12] * l6) * (cos(q2 + q4) + cos(-q2 + q4))
        + h * ((l4 - l5) * (t[12] + t[11]) - t[9]) * (cos(q5 - q2 + q4) + cos(q5 + q2 + q4))
        + h * (t[8] + t[6]) * (sin(q2 + q4) + sin(-q2 + q4))
        + h * (sin(q5 + q2 + q4) + sin(q5 - q2 + q4)) * t[10]
    )
    m14 = (
        h * ((l4 - l5) * (t[11] + t[12]) - t[9]) * (cos(q5 + q2 + q4) + cos(q5 - q2 + q4))
        + h * (sin(q5 + q2 + q4) + sin(q5 - q2 + q4)) * t[10]
    )
    c2 = cos(2 * q5 + 2 * q4)
    m22 = (
        ((l5 - l4) * (sin(q5) + sin(q5 + 2 * q4)) - 2 * d * cos(q4)) * t[8] + t[4]  # R2, R3
        + (-2 * d * cos(q4 + q5) - l4 * sin(2 * q5 + 2 * q4)) * t[10] + t[12] * d**2
        + (
            (h - h * c2) * (l5**2 + l4**2) + 2 * l4 * d * sin(q4 + q5) + d6**2 + d**2
            + ((c2 - 1) * l4 - 2 * d * sin(q4 + q5)) * l5
        ) * t[11]
        + ((cos(2 * q4) - cos(q5) - 1 + cos(q5 + 2 * q4)) * l4 - 2 * d * sin(q4)) * t[5]
        - 2 * (sin(q4 + q5) * l5 + sin(q4) * l6) * d * t[12]
        + ((cos(q5 + 2 * q4) - cos(q5)) * (l4 - l5) - 2 * d * sin(q4)) * t[7]
        - h * t[12] * (cos(2 * q4) - 1) * l6**2
        - h * (c2 - 1) * (l5**2 + l4**2) * t[12]
        + (-l4 * (sin(2 * q4) + sin(q5 + 2 * q4) + sin(q5)) - 2 * cos(q4) * d) * t[6]
        + ((c2 - 1) * l4 + (cos(q5) - cos(q5 + 2 * q4)) * l6) * l5 * t[12]
        + ((c2 - 1) * l4 - 2 * d * sin(q4 + q5)) * t[9]  # R4: the sign is "+"
        + (2 * sin(q4 + q5) * d - (cos(q5) - cos(q5 + 2 * q4)) * l6) * l4 * t[12]  # P1
    )
    m23 = (
        -t[7] * d6 * cos(q4) + t[8] * d6 * sin(q4) + t[11] * d6 * (l4 - l5) * cos(q4 + q5)
    )
    m24 = t[11] * d6 * (l4 - l5) * cos(q4 + q5)
    m33 = (
        (((l5 - l6) * l4 + 2 * l5 * l6) * t[12] + l5 * l4 * t[11] + (t[9] - t[5] - t[7]) * l4
         + 2 * t[7] * l5) * cos(q5)
        + l4 * (t[6] + t[8]) * sin(2 * q4)
        - l4 * ((h * l4 + l6) * t[12] + h * l4 * t[11] + t[5] + t[7]) * cos(2 * q4)
        - l4 * ((l6 + l5) * t[12] + l5 * t[11] + t[9] + t[7] + t[5]) * cos(q5 + 2 * q4)
        + (t[8] + t[10] + t[6]) * l4 * sin(q5 + 2 * q4)
        + ((2 * l5 - l4) * t[8] - (t[6] + t[10]) * l4) * sin(q5)
        + (l4**2 + (l6 - l5) * l4 + l5**2 + l6**2) * t[12]
        + ((h * l4 - l5) * (t[12] + t[11]) - t[9]) * l4 * c2
        + (l5**2 - l5 * l4 + l4**2) * t[11]
        + (t[7] - t[9] + sin(2 * q5 + 2 * q4) * t[10] - t[5]) * l4
    )
    m34 = (
        h * (sin(q5 + 2 * q4) - sin(q5)) * l4 * t[6] + h * t[12] * (c2 + 1) * l4**2
        + (h * cos(q5) - c2 - h * cos(q5 + 2 * q4) - 1) * l4 * t[9]
        + (h * sin(q5 + 2 * q4) + sin(2 * q5 + 2 * q4) - h * sin(q5)) * l4 * t[10]
        + (l5 * cos(q5) - h * (cos(q5) + cos(q5 + 2 * q4)) * l4) * t[7]
        + ((l5 - h * l4) * sin(q5) + h * l4 * sin(q5 + 2 * q4)) * t[8] + t[12] * l5**2
        + t[11] * (l5**2 + h * (cos(q5) - cos(q5 + 2 * q4)) * l4 * l5
                   + h * (1 + c2) * (l4**2 - 2 * l4 * l5))  # R8
        - h * (cos(q5) + cos(q5 + 2 * q4)) * l4 * t[5]
        # P3: the garbled last line
        + (cos(q5) * l6 - h * (2 + 2 * c2 + cos(q5 + 2 * q4) - cos(q5)) * l4) * l5 * t[12]
        - h * (cos(q5) + cos(q5 + 2 * q4)) * l6 * l4 * t[12]
    )
    m44 = (
        ((h * l4**2 - l5 * l4) * (t[12] + t[11]) - l4 * t[9]) * c2
        + (h * l4**2 - l5 * l4 + l5**2) * (t[12] + t[11])
        + (sin(2 * q5 + 2 * q4) * t[10] - t[9]) * l4
    )
    return sp.Matrix([
        [m11, m12, m13, m14],
        [m12, m22, m23, m24],
        [m13, m23, m33, m34],
        [m14, m24, m34, m44],
    ])


def _printed_coriolis(q, qd, th):
    """The C matrix as printed in Appendix A, repaired (R5-R7, P2). Only a check of M."""
    _, q2, q4, q5 = q
    _, v2, v4, v5 = qd
    t = (None,) + tuple(th)
    d, d6 = sp.Float(D20), sp.Float(D6)
    l4, l5, l6 = sp.Float(L4), sp.Float(L5), sp.Float(L6)
    h = sp.Rational(1, 2)
    sin, cos = sp.sin, sp.cos
    s2 = sin(2 * q5 + 2 * q4)
    c2 = cos(2 * q5 + 2 * q4)
    k = t[9] + (l5 - l4) * (t[12] + t[11])

    c12 = (
        h * (t[7] + t[5] + l6 * t[12]) * ((v2 - v4) * sin(q4 - q2) + (v2 + v4) * sin(q2 + q4))
        - ((t[12] + t[11]) * d + t[3]) * v2 * cos(q2)
        + h * k * ((v4 + v2 + v5) * sin(q5 + q2 + q4) + (v2 - v4 - v5) * sin(q5 - q2 + q4))
        - (t[2] + d6 * t[11]) * v2 * sin(q2)
        + h * (t[8] + t[6]) * ((v2 - v4) * cos(q4 - q2) + (v2 + v4) * cos(q2 + q4))
        + h * ((v2 - v4 - v5) * cos(q5 - q2 + q4) + (v4 + v2 + v5) * cos(q5 + q2 + q4)) * t[10]
    )
    c13 = (
        h * (t[8] + t[6]) * ((v4 - v2) * cos(q4 - q2) + (v2 + v4) * cos(q2 + q4))
        + h * k * ((v4 + v2 + v5) * sin(q5 + q2 + q4) + (v4 - v2 + v5) * sin(q5 - q2 + q4))
        + h * (t[5] + t[7] + l6 * t[12]) * ((v4 - v2) * sin(q4 - q2) + (v2 + v4) * sin(q2 + q4))
        + h * ((v4 + v2 + v5) * cos(q5 + q2 + q4) + (v4 + v5 - v2) * cos(q5 - q2 + q4)) * t[10]
    )
    c14 = (
        h * ((v4 + v2 + v5) * cos(q5 + q2 + q4) + (v4 - v2 + v5) * cos(q5 - q2 + q4)) * t[10]
        + h * k * ((v4 + v2 + v5) * sin(q5 + q2 + q4) + (v4 + v5 - v2) * sin(q5 - q2 + q4))
    )
    c22 = (
        -h * (l4 * t[6] - l5 * t[8] + t[8] * l4) * ((2 * v4 + v5) * cos(2 * q4 + q5) + v5 * cos(q5))
        - v4 * d * (t[5] + t[7] + l6 * t[12]) * cos(q4)
        - (v4 + v5) * k * d * cos(q4 + q5)
        - h * (v4 + v5) * (2 * l4 * t[9] - (l5 - l4) ** 2 * (t[12] + t[11])) * s2
        - h * v4 * (2 * l4 * t[5] - l6**2 * t[12]) * sin(2 * q4)
        - v4 * l4 * t[6] * cos(2 * q4)
        # R6: the garbled last line
        + h * (l4 * (t[5] + t[7]) + l6 * t[12] * (l4 - l5) - l5 * t[7])
        * (v5 * sin(q5) - (2 * v4 + v5) * sin(2 * q4 + q5))
        - (v4 + v5) * c2 * l4 * t[10] + d * v4 * (t[8] + t[6]) * sin(q4)
        + d * (v4 + v5) * t[10] * sin(q4 + q5)  # P2
    )
    c23 = (
        h * v2 * (l6**2 * t[12] - 2 * l4 * t[5]) * sin(2 * q4) - v2 * c2 * l4 * t[10]
        + h * v2 * ((l5 - l4) ** 2 * (t[12] + t[11]) - 2 * l4 * t[9]) * s2
        + (v2 * d * t[10] + d6 * t[11] * (v4 + v5) * (l5 - l4)) * sin(q4 + q5)
        - k * d * v2 * cos(q4 + q5)
        + v2 * ((l5 - l4) * (l6 * t[12] + t[7]) - l4 * t[5]) * sin(2 * q4 + q5)
        + (v4 * d6 * t[8] - v2 * (l6 * t[12] + t[7] + t[5]) * d) * cos(q4)
        + (v2 * (t[8] + t[6]) * d + v4 * d6 * t[7]) * sin(q4)
        + v2 * ((l5 - l4) * t[8] - l4 * t[6]) * cos(2 * q4 + q5) - v2 * l4 * t[6] * cos(2 * q4)
    )
    c24 = (
        ((v4 + v5) * (l5 - l4) * d6 * t[11] + v2 * d * t[10]) * sin(q4 + q5)
        + h * v2 * ((l5 - l4) ** 2 * (t[12] + t[11]) - 2 * l4 * t[9]) * s2
        - k * d * v2 * cos(q4 + q5)
        - v2 * l4 * t[10] * c2
        - h * v2 * (l4 * t[6] + t[8] * (l4 - l5)) * (cos(q5) + cos(2 * q4 + q5))
        + h * v2 * ((l5 - l4) * (l6 * t[12] + t[7]) - l4 * t[5]) * (sin(2 * q4 + q5) - sin(q5))
    )
    c32 = (
        v2 * l4 * t[10] * c2 + v2 * l4 * t[6] * cos(2 * q4)
        + v2 * d * k * cos(q4 + q5)
        - v2 * d * sin(q4 + q5) * t[10] + h * v2 * (2 * l4 * t[5] - l6**2 * t[12]) * sin(2 * q4)
        + v2 * (l4 * t[5] - (l5 - l4) * (l6 * t[12] + t[7])) * sin(2 * q4 + q5)
        + h * v2 * (-(l5 - l4) ** 2 * (t[12] + t[11]) + 2 * l4 * t[9]) * s2
        + v2 * d * (t[5] + t[7] + l6 * t[12]) * cos(q4) - v2 * d * (t[8] + t[6]) * sin(q4)
        + v2 * (l4 * t[6] + t[8] * (l4 - l5)) * cos(2 * q4 + q5)
    )
    big = (l5 + l6) * t[12] + t[7] + l5 * t[11] + t[5] + t[9]
    c33 = (
        h * l4 * (v4 + v5) * ((2 * l5 - l4) * (t[12] + t[11]) + 2 * t[9]) * s2
        - h * v5 * ((2 * l5 * l6 - l6 * l4 + l5 * l4) * t[12] + (2 * l5 - l4) * t[7]
                    + t[11] * l5 * l4 + l4 * (t[9] - t[5])) * sin(q5)
        + l4 * (v4 + v5) * t[10] * c2
        + h * l4 * (2 * v4 + v5) * big * sin(2 * q4 + q5)
        + l4 * v4 * (t[8] + t[6]) * cos(2 * q4)
        + h * l4 * v4 * ((l4 + 2 * l6) * t[12] + 2 * t[7] + l4 * t[11] + 2 * t[5]) * sin(2 * q4)
        + h * l4 * (2 * v4 + v5) * (t[8] + t[6] + t[10]) * cos(2 * q4 + q5)
        - h * v5 * (l4 * (t[6] + t[10]) + t[8] * (l4 - 2 * l5)) * cos(q5)
    )
    c34 = (
        (h * (t[8] + t[10] + t[6]) * cos(2 * q4 + q5) + t[10] * c2) * l4 * (v4 + v5)
        - h * (v4 + v5) * (l5 * l4 * t[12] + (2 * l5 - l4) * (t[7] + l6 * t[12])
                           + t[11] * l5 * l4 + l4 * (t[9] - t[5])) * sin(q5)
        + h * l4 * (v4 + v5) * big * sin(2 * q4 + q5)
        + h * l4 * (v4 + v5) * ((2 * l5 - l4) * (t[12] + t[11]) + 2 * t[9]) * s2
        + h * (v4 + v5) * ((2 * l5 - l4) * t[8] - l4 * (t[10] + t[6])) * cos(q5)
    )
    c42 = (
        v2 * d * k * cos(q4 + q5)
        + h * v2 * ((l5 - l4) * (l6 * t[12] + t[7]) - l4 * t[5]) * (sin(q5) - sin(2 * q4 + q5))
        + h * v2 * (2 * l4 * t[9] - (t[12] + t[11]) * (l5 - l4) ** 2) * s2
        + v2 * l4 * t[10] * c2 - v2 * d * t[10] * sin(q4 + q5)
        + h * v2 * (l4 * t[6] - (l5 - l4) * t[8]) * (cos(q5) + cos(2 * q4 + q5))
    )
    c43 = (
        h * v4 * (l4 * (t[9] - t[5] + t[11] * l5) + (2 * l5 * l6 - l6 * l4 + l5 * l4) * t[12]
                  + (2 * l5 - l4) * t[7]) * sin(q5)
        + l4 * (v4 + v5) * t[10] * c2
        + h * v4 * l4 * big * sin(2 * q4 + q5)  # R7
        + h * v4 * l4 * (t[8] + t[6] + t[10]) * cos(2 * q4 + q5)
        + h * l4 * (v4 + v5) * ((2 * l5 - l4) * (t[12] + t[11]) + 2 * t[9]) * s2
        + h * v4 * (l4 * (t[6] + t[10]) + t[8] * (l4 - 2 * l5)) * cos(q5)
    )
    c44 = (
        h * l4 * (v4 + v5) * ((2 * l5 - l4) * (t[12] + t[11]) + 2 * t[9]) * s2
        + l4 * (v4 + v5) * t[10] * c2
    )
    z = sp.Integer(0)
    return sp.Matrix([
        [z, c12, c13, c14],
        [z, c22, c23, c24],
        [z, c32, c33, c34],
        [z, c42, c43, c44],
    ])


def _potential(q, th):
    """P(q) of crates/cft-model/docs/repairs.md: g is its gradient."""
    _, _, q4, q5 = q
    t = (None,) + tuple(th)
    l4, l5, l6 = sp.Float(L4), sp.Float(L5), sp.Float(L6)
    return sp.Float(GRAVITY) * (
        (t[9] + l5 * (t[11] + t[12])) * sp.cos(q4 + q5) - t[10] * sp.sin(q4 + q5)
        - (t[6] + t[8]) * sp.sin(q4)
        + (t[5] + t[7] + l4 * t[11] + (l4 + l6) * t[12]) * sp.cos(q4)
    )


def _printed_gravity(q, th):
    _, _, q4, q5 = q
    t = (None,) + tuple(th)
    l4, l5, l6 = sp.Float(L4), sp.Float(L5), sp.Float(L6)
    g = sp.Float(GRAVITY)
    g3 = (
        -g * (t[9] + t[12] * l5 + l5 * t[11]) * sp.sin(q4 + q5) - g * (t[6] + t[8]) * sp.cos(q4)
        - g * (t[5] + t[12] * (l6 + l4) + l4 * t[11] + t[7]) * sp.sin(q4)
        - g * t[10] * sp.cos(q4 + q5)
    )
    g4 = -g * (t[9] + t[12] * l5 + l5 * t[11]) * sp.sin(q4 + q5) - g * t[10] * sp.cos(q4 + q5)
    return sp.Matrix([0, 0, g3, g4])


def _christoffel_coriolis(m, q, qd):
    """C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i."""
    n = 4
    dm = [m.diff(qi) for qi in q]
    c = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            c[k, j] = sum(
                sp.Rational(1, 2) * (dm[i][k, j] + dm[j][k, i] - dm[k][i, j]) * qd[i]
                for i in range(n)
            )
    return c


@functools.cache
def _compiled():
    """Lambdified numeric functions, built once per process."""
    q, qd, th, arm = _symbols()
    m = _mass_matrix_appendix_a(q, th) + sp.diag(*arm)
    c = _christoffel_coriolis(m, q, qd)
    p = _potential(q, th)
    g = sp.Matrix([p.diff(qi) for qi in q])
    qdv = sp.Matrix(qd)
    args = (q, qd, th, arm)
    kin = (qdv.T * m * qdv)[0, 0] / 2
    return {
        "M": sp.lambdify((q, th, arm), m, modules="numpy", cse=True),
        "Cqd": sp.lambdify(args, c * qdv, modules="numpy", cse=True),
        "C": sp.lambdify(args, c, modules="numpy", cse=True),
        "printed_Cqd": sp.lambdify((q, qd, th), _printed_coriolis(q, qd, th) * qdv,
                                   modules="numpy", cse=True),
        "g": sp.lambdify((q, th), g, modules="numpy", cse=True),
        "printed_g": sp.lambdify((q, th), _printed_gravity(q, th), modules="numpy"),
        "P": sp.lambdify((q, th), p, modules="numpy"),
        "K": sp.lambdify(args, kin, modules="numpy", cse=True),
    }


def _friction_symbolic(qd, th):
    """f(qd) of eq. 2.3 (R9, R10) as sympy expressions."""
    t = th
    return sp.Matrix([
        t[12 + j] * qd[j] + t[16 + j] * sp.tanh(t[24 + j] * qd[j])
        + t[20 + j] * sp.tanh(t[28 + j] * qd[j])
        for j in range(4)
    ])


def _tool_coordinates_symbolic(q):
    """Eq. 4.1 as sympy expressions."""
    q1, q2, q4, q5 = q
    l4, l6 = sp.Float(L4), sp.Float(L6)
    return sp.Matrix([
        sp.Float(0.25) - (l4 + l6) * (sp.cos(q4 + q5) + sp.cos(q4)),
        sp.Float(D20) - sp.Float(DS) - l6 * (sp.sin(q4 + q5) + sp.sin(q4)),
        q2 + sp.Float(2.4),
        q1 - sp.Float(DS),
    ])


@functools.cache
def _compiled_derivatives():
    """The symbolic partial derivatives of the model's terms (sympy `diff`), lambdified once
    per process, for the exact Jacobian of the first-order ODE (CftReference.linearisation)."""
    q, qd, th, arm = _symbols()
    m = _mass_matrix_appendix_a(q, th) + sp.diag(*arm)
    qdv = sp.Matrix(qd)
    cqd = _christoffel_coriolis(m, q, qd) * qdv
    p = _potential(q, th)
    g = sp.Matrix([p.diff(qi) for qi in q])
    f = _friction_symbolic(qd, th)
    kin = (qdv.T * m * qdv)[0, 0] / 2
    args = (q, qd, th, arm)
    lam = functools.partial(sp.lambdify, modules="numpy", cse=True)
    return {
        "dM": lam((q, th, arm), [m.diff(qi) for qi in q]),
        "dCqd_dq": lam(args, cqd.jacobian(q)),
        "dCqd_dqd": lam(args, cqd.jacobian(qd)),
        "dg_dq": lam((q, th), g.jacobian(q)),
        "df_dqd": lam((qd, th), f.jacobian(qd)),
        "dK_dq": lam(args, sp.Matrix([kin]).jacobian(q)),
        "dK_dqd": lam(args, sp.Matrix([kin]).jacobian(qd)),
        "dP_dq": lam((q, th), sp.Matrix([p]).jacobian(q)),
        "dxc_dq": lam((q,), _tool_coordinates_symbolic(q).jacobian(q)),
    }


class CftReference:
    """The reference plant of one robot: M, C, g, f and an accurate integrator."""

    def __init__(self, robot: int, armature, theta=None):
        self.theta = np.array(TABLE_B1[robot] if theta is None else theta, dtype=float)
        self.armature = np.array(armature, dtype=float)
        self._f = _compiled()

    def mass_matrix(self, q):
        return np.array(self._f["M"](q, self.theta, self.armature), dtype=float)

    def coriolis_times_qd(self, q, qd):
        return np.array(self._f["Cqd"](q, qd, self.theta, self.armature), dtype=float).ravel()

    def coriolis(self, q, qd):
        return np.array(self._f["C"](q, qd, self.theta, self.armature), dtype=float)

    def printed_coriolis_times_qd(self, q, qd):
        return np.array(self._f["printed_Cqd"](q, qd, self.theta), dtype=float).ravel()

    def gravity(self, q):
        return np.array(self._f["g"](q, self.theta), dtype=float).ravel()

    def printed_gravity(self, q):
        return np.array(self._f["printed_g"](q, self.theta), dtype=float).ravel()

    def friction(self, qd):
        t = self.theta
        qd = np.asarray(qd, dtype=float)
        return t[12:16] * qd + t[16:20] * np.tanh(t[24:28] * qd) + t[20:24] * np.tanh(t[28:32] * qd)

    def energy(self, q, qd):
        """Total energy K + P."""
        return float(self._f["K"](q, qd, self.theta, self.armature)) + float(
            self._f["P"](q, self.theta))

    def acceleration(self, q, qd, tau):
        rhs = np.asarray(tau, dtype=float) - self.coriolis_times_qd(q, qd) - self.gravity(q) \
            - self.friction(qd)
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def linearisation(self, x, tau):
        """A = dF/dx (8x8) and B = dF/dtau (8x4) of xdot = F(x, tau) = [qd; qdd], from the
        symbolic partial derivatives: M qdd = tau - C qd - g - f gives
        dqdd/dz = M^-1 (d(tau - C qd - g - f)/dz - (dM/dz) qdd) for z in (q, qd), and M^-1
        for tau."""
        d = _compiled_derivatives()
        x = np.asarray(x, dtype=float)
        q, qd = x[:4], x[4:]
        th, arm = self.theta, self.armature
        m = self.mass_matrix(q)
        qdd = self.acceleration(q, qd, tau)
        dm = [np.array(mi, dtype=float) for mi in d["dM"](q, th, arm)]
        drhs_dq = -(np.array(d["dCqd_dq"](q, qd, th, arm), dtype=float)
                    + np.array(d["dg_dq"](q, th), dtype=float))
        drhs_dqd = -(np.array(d["dCqd_dqd"](q, qd, th, arm), dtype=float)
                     + np.array(d["df_dqd"](qd, th), dtype=float))
        dm_qdd = np.column_stack([dmi @ qdd for dmi in dm])
        a = np.zeros((8, 8))
        a[:4, 4:] = np.eye(4)
        a[4:, :4] = np.linalg.solve(m, drhs_dq - dm_qdd)
        a[4:, 4:] = np.linalg.solve(m, drhs_dqd)
        b = np.zeros((8, 4))
        b[4:, :] = np.linalg.inv(m)
        return a, b

    def output_jacobian(self, x):
        """d y/dx of the outputs [q, qd, x_c (eq. 4.1), smallest eigenvalue of M, K + P, K]
        (15x8), from the symbolic derivatives (the eigenvalue's by v^T (dM/dq_i) v with the
        unit eigenvector v of a simple smallest eigenvalue)."""
        d = _compiled_derivatives()
        x = np.asarray(x, dtype=float)
        q, qd = x[:4], x[4:]
        th, arm = self.theta, self.armature
        c = np.zeros((15, 8))
        c[:8, :8] = np.eye(8)
        c[8:12, :4] = np.array(d["dxc_dq"](q), dtype=float)
        _, vectors = np.linalg.eigh(self.mass_matrix(q))
        v = vectors[:, 0]
        c[12, :4] = [v @ np.array(mi, dtype=float) @ v for mi in d["dM"](q, th, arm)]
        dk_dq = np.array(d["dK_dq"](q, qd, th, arm), dtype=float).ravel()
        dk_dqd = np.array(d["dK_dqd"](q, qd, th, arm), dtype=float).ravel()
        c[13, :4] = dk_dq + np.array(d["dP_dq"](q, th), dtype=float).ravel()
        c[13, 4:] = dk_dqd
        c[14, :4] = dk_dq
        c[14, 4:] = dk_dqd
        return c

    def rhs(self, _t, x, tau):
        q, qd = x[:4], x[4:]
        return np.concatenate([qd, self.acceleration(q, qd, tau)])

    def step(self, x, tau, h, rtol=1e-12, atol=1e-12):
        """Integrate x over [0, h] with tau held (DOP853, tight tolerances)."""
        sol = solve_ivp(self.rhs, (0.0, h), x, method="DOP853", rtol=rtol, atol=atol,
                        args=(np.asarray(tau, dtype=float),))
        if not sol.success:
            raise RuntimeError(sol.message)
        return sol.y[:, -1]


def forward_kinematics(q):
    """Eq. 4.1: the Cartesian coordinates x_c of the tool."""
    q1, q2, q4, q5 = q
    return np.array([
        0.25 - (L4 + L6) * (math.cos(q4 + q5) + math.cos(q4)),
        D20 - DS - L6 * (math.sin(q4 + q5) + math.sin(q4)),
        q2 + 2.4,
        q1 - DS,
    ])


def inverse_kinematics(xc, elbow_sign=-1.0):
    """Inverse of eq. 4.1; elbow_sign = -1 gives the q5 < 0 branch."""
    cs = (0.25 - xc[0]) / (L4 + L6)
    ss = (D20 - DS - xc[1]) / L6
    rho = math.hypot(cs, ss)
    if rho > 2.0:
        raise ValueError("out of reach")
    q5 = elbow_sign * 2.0 * math.acos(rho / 2.0)
    q4 = math.atan2(ss, cs) - q5 / 2.0
    return np.array([xc[3] + DS, xc[2] - 2.4, q4, q5])


def table_4_1_start():
    """The Table 4.1 start on the q5 < 0 branch."""
    return inverse_kinematics(TABLE_4_1_X0, -1.0)


#: The set-point step of the closed-loop accuracy check (tests/python/test_plant_accuracy.py,
#: tools/plant_tolerance_sweep.py): q_ref = Table 4.1 start + this, per joint (m, rad, rad, rad).
SETPOINT_STEP = np.array([0.01, 0.02, 0.02, -0.02])


def pd_controller(model, q_ref):
    """tau_n = g(q_n) + Kp (q_ref - q_n) - Kd qd_n (eqs. 4.3, 4.4), from the true state."""
    def tau(x):
        q, qd = x[:4], x[4:]
        return model.gravity(q) + KP @ (q_ref - q) - KD @ qd
    return tau
