"""Export the CFT robot dynamics (eq. 2.2) as common-subexpression-eliminated C code.

Builds M(q) (Appendix A, repaired: R1-R4, R8, P1, P3, plus a diagonal armature), the
Christoffel C(q, qd) qd, g(q) = grad P(q) and the friction f(qd) of eq. 2.3 (tanh form, R9,
R10) symbolically, from the same reading as tools/cftsync/reference.py (imported, not
retyped), applies sympy.cse and writes C code for one forward-dynamics-equivalent
evaluation: the terms M, C qd, g, f and a plain 4x4 Cholesky solve of M qdd = tau - C qd - g - f.

Two variants are written, so that the benchmark can tell what trigonometric sharing is worth:

* ``trig``: the expressions as the appendix writes them; every distinct sin/cos argument
  (q2 + q4, 2 q4 + 2 q5, ...) is its own libm call after CSE.
* ``poly``: every sin/cos of a sum is expanded by the addition theorems (sympy.expand_trig)
  down to sin/cos of q2, q4, q5, so the C code calls libm for three angles only, like
  cft-model's ``Trig``.

The generated file is committed (crates/cft-perf/csrc/dynamics_cse.c) so that the benchmark
needs no Python; regenerate it with

    .venv/bin/python -m tools.dynamics_codegen            # from the repository root

(it takes a few seconds: the Christoffel symbols are differentiated symbolically).
"""

from __future__ import annotations

import argparse
import pathlib
import time

import sympy as sp
from sympy.printing.c import C99CodePrinter

from .cftsync import reference as ref
from .cftsync.paths import REPO

DEFAULT_OUT = REPO / "crates" / "cft-perf" / "csrc" / "dynamics_cse.c"


class Printer(C99CodePrinter):
    """C99 printer that writes small integer powers as products (pow() is not always
    folded by the compiler without -ffast-math) and 1/2 as 0.5."""

    def _print_Pow(self, expr):
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 1 < int(exp) <= 4:
            b = self.parenthesize(base, 100)
            return "(" + "*".join([b] * int(exp)) + ")"
        if exp == -1:
            return "(1.0/" + self.parenthesize(base, 100) + ")"
        return super()._print_Pow(expr)

    def _print_Rational(self, expr):
        return repr(float(expr.p) / float(expr.q))


def model_terms():
    """[M upper triangle (10, row-major), C qd (4), g (4), f (4)] and the symbols."""
    q, qd, th, arm = ref._symbols()
    m = ref._mass_matrix_appendix_a(q, th) + sp.diag(*arm)
    c = ref._christoffel_coriolis(m, q, qd)
    cqd = list(c * sp.Matrix(qd))
    potential = ref._potential(q, th)
    g = [potential.diff(qi) for qi in q]
    # eq. 2.3 with R9 (tanh) and R10 (B_v qd); theta_13.. at index 12 (0-based).
    f = [
        th[12 + j] * qd[j] + th[16 + j] * sp.tanh(th[24 + j] * qd[j])
        + th[20 + j] * sp.tanh(th[28 + j] * qd[j])
        for j in range(4)
    ]
    upper = [m[i, j] for i in range(4) for j in range(i, 4)]
    return upper + cqd + g + f, (q, qd, th, arm)


def expand_angles(exprs, q):
    """Every sin/cos of a sum of q2, q4, q5 in terms of sin/cos of q2, q4, q5 (symbols)."""
    _, q2, q4, q5 = q
    s = sp.symbols("s2 s4 s5")
    c = sp.symbols("c2 c4 c5")
    out = []
    for e in exprs:
        e = sp.expand_trig(e)
        e = e.subs({sp.sin(q2): s[0], sp.sin(q4): s[1], sp.sin(q5): s[2],
                    sp.cos(q2): c[0], sp.cos(q4): c[1], sp.cos(q5): c[2]})
        assert not e.has(sp.sin) and not e.has(sp.cos), "an angle was not expanded"
        out.append(e)
    prelude = [
        "const double s2 = sin(q2), c2 = cos(q2);",
        "const double s4 = sin(q4), c4 = cos(q4);",
        "const double s5 = sin(q5), c5 = cos(q5);",
    ]
    return out, prelude


def c_function(name, exprs, symbols, prelude):
    """The C body of `static inline void <name>(...)` filling m[16], cqd, g, f."""
    q, qd, th, arm = symbols
    printer = Printer()
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    lines = [
        f"static inline void {name}(const double *restrict q, const double *restrict qd,",
        "        const double *restrict th, const double *restrict arm,",
        "        double *restrict m, double *restrict cqd, double *restrict g, double *restrict f)",
        "{",
    ]
    for i, sym in enumerate(q):
        lines.append(f"    const double {sym} = q[{i}];")
    for i, sym in enumerate(qd):
        lines.append(f"    const double {sym} = qd[{i}];")
    for i, sym in enumerate(th):
        lines.append(f"    const double {sym} = th[{i}];")
    for i, sym in enumerate(arm):
        lines.append(f"    const double {sym} = arm[{i}];")
    lines.append(f"    (void){q[0]}; (void){qd[0]};")
    lines += ["    " + p for p in prelude]
    for sym, e in replacements:
        lines.append(f"    const double {sym} = {printer.doprint(e)};")
    k = 0
    for i in range(4):
        for j in range(i, 4):
            v = printer.doprint(reduced[k])
            lines.append(f"    m[{4 * i + j}] = {v};")
            if i != j:
                lines.append(f"    m[{4 * j + i}] = m[{4 * i + j}];")
            k += 1
    for name_, offset in (("cqd", 10), ("g", 14), ("f", 18)):
        for j in range(4):
            lines.append(f"    {name_}[{j}] = {printer.doprint(reduced[offset + j])};")
    lines.append("}")
    ops = sum(sp.count_ops(e) for _, e in replacements) + sum(sp.count_ops(e) for e in reduced)
    return "\n".join(lines), len(replacements), ops


CHOLESKY = r"""
/* M qdd = rhs for a symmetric positive definite 4x4 M (row-major), by Cholesky M = L L^T.
 * Returns 0, or 1 if M is not (numerically) positive definite. */
static inline int cholesky_solve4(const double *restrict a, const double *restrict b, double *restrict x)
{
    double l[4][4] = {{0.0}};
    for (int j = 0; j < 4; ++j) {
        double d = a[4 * j + j];
        for (int k = 0; k < j; ++k)
            d -= l[j][k] * l[j][k];
        if (!(d > 0.0))
            return 1;
        const double ljj = sqrt(d);
        l[j][j] = ljj;
        for (int i = j + 1; i < 4; ++i) {
            double s = a[4 * i + j];
            for (int k = 0; k < j; ++k)
                s -= l[i][k] * l[j][k];
            l[i][j] = s / ljj;
        }
    }
    double y[4];
    for (int i = 0; i < 4; ++i) {
        double s = b[i];
        for (int k = 0; k < i; ++k)
            s -= l[i][k] * y[k];
        y[i] = s / l[i][i];
    }
    for (int i = 3; i >= 0; --i) {
        double s = y[i];
        for (int k = i + 1; k < 4; ++k)
            s -= l[k][i] * x[k];
        x[i] = s / l[i][i];
    }
    return 0;
}
"""


def exported(variant):
    return f"""
/* M (16, row-major, armature included), C(q, qd) qd, g(q), f(qd) at one state. */
void cft_cse_terms_{variant}(const double *q, const double *qd, const double *th, const double *arm,
        double *m, double *cqd, double *g, double *f)
{{
    terms_{variant}(q, qd, th, arm, m, cqd, g, f);
}}

/* qdd = M^-1 (tau - C qd - g - f). Returns 0, or 1 if M is not positive definite. */
int cft_cse_forward_dynamics_{variant}(const double *q, const double *qd, const double *tau,
        const double *th, const double *arm, double *qdd)
{{
    double m[16], cqd[4], g[4], f[4], rhs[4];
    terms_{variant}(q, qd, th, arm, m, cqd, g, f);
    for (int i = 0; i < 4; ++i)
        rhs[i] = tau[i] - cqd[i] - g[i] - f[i];
    return cholesky_solve4(m, rhs, qdd);
}}
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    started = time.time()
    exprs, symbols = model_terms()
    trig_body, trig_n, trig_ops = c_function("terms_trig", exprs, symbols, [])
    poly_exprs, prelude = expand_angles(exprs, symbols[0])
    poly_body, poly_n, poly_ops = c_function("terms_poly", poly_exprs, symbols, prelude)
    header = f"""/* GENERATED FILE - do not edit.
 *
 * Generated by tools/dynamics_codegen.py (sympy {sp.__version__}) from the model reading of
 * tools/cftsync/reference.py: M(q) of Appendix A (repairs R1-R4, R8, P1, P3) plus the
 * armature, C(q, qd) qd from the Christoffel symbols of M, g = grad P, f of eq. 2.3 (tanh).
 * Regenerate with:  .venv/bin/python -m tools.dynamics_codegen
 *
 * variant trig: {trig_n} common subexpressions, {trig_ops} operations after CSE
 * variant poly: {poly_n} common subexpressions, {poly_ops} operations after CSE
 *               (sin/cos of q2, q4, q5 only)
 *
 * Inputs: q = [q1, q2, q4, q5], qd likewise, th = theta_1..theta_32 (Table B.1 order),
 * arm = armature [4]. Compiled with -O2 by crates/cft-perf/build.rs.
 */
#include <math.h>
"""
    text = "\n".join([header, CHOLESKY, trig_body, exported("trig"), poly_body, exported("poly")])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out} in {time.time() - started:.0f} s: trig {trig_n} subexpressions / "
          f"{trig_ops} ops, poly {poly_n} subexpressions / {poly_ops} ops")


if __name__ == "__main__":
    main()
