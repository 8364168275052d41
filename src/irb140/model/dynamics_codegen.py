"""Generate :mod:`irb140.model.dynamics_generated` from the recursive Newton–Euler algorithm.

Run ``python -m irb140.model.dynamics_codegen`` (needs the ``codegen`` extra,
sympy) after changing :mod:`irb140.model.newton_euler`. The generator runs the very
same :func:`irb140.model.newton_euler.rnea` on sympy symbols, so nothing is pasted:

* ``M(q)``: the Jacobian of the torques with respect to ``qdd`` (qd = 0, g = 0);
* ``G(q)``: the torques at qd = qdd = 0;
* ``C(q, qd)``: from the Christoffel symbols of M,
  ``C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i``, the
  factorisation for which ``dM/dt - 2C`` is skew-symmetric;
* ``M(q)`` together with the bias ``C(q, qd) qd + G(q)``, for forward dynamics.

All inertial and geometric parameters stay symbolic (the 35-number vector of
:meth:`RobotParameters.dynamic_vector`), so the generated code serves any
parameter override. Common subexpressions are shared with ``sympy.cse``.
The test suite regenerates the text and checks that the committed file is
current.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

HEADER = '''"""Closed-form M(q), C(q, qd), G(q) of the 3-DOF IRB140.

GENERATED FILE, DO NOT EDIT. Regenerate with ``python -m irb140.model.dynamics_codegen``
(generator: src/irb140/dynamics_codegen.py, from the recursive Newton-Euler
algorithm in src/irb140/newton_euler.py; sympy {version}).

Arguments: ``q``, ``qd`` sequences of 3 float (rad, rad/s); ``p`` the 35-number
parameter vector of ``RobotParameters.dynamic_vector()`` (SI units). With
``cos=numpy.cos, sin=numpy.sin`` the joint values may be arrays: every entry of
the result is then an array (or a constant 0) over the samples.
"""

from math import cos, sin

'''

PARAM_NAMES = ["a1", "a2", "a3", "d1", "g"] + [
    f"{name}{i}" for i in (1, 2, 3) for name in ("m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
]

OUTPUT = pathlib.Path(__file__).with_name("dynamics_generated.py")
#: The same hot-path dynamics in C, for the numeric core (src/irb140/core).
C_OUTPUT = pathlib.Path(__file__).resolve().parents[1] / "core" / "dynamics_generated.h"


def _symbolic_inertial(p) -> list:
    """Per-link ``(m, com, inertia)`` of the symbolic parameter vector, for :func:`rnea`."""
    inertial = []
    for i in range(3):
        m, cx, cy, cz, ixx, ixy, ixz, iyy, iyz, izz = p[5 + 10 * i : 15 + 10 * i]
        inertial.append((m, (cx, cy, cz), ((ixx, ixy, ixz), (ixy, iyy, iyz), (ixz, iyz, izz))))
    return inertial


def _symbolic_model():
    import sympy as sp

    from irb140.model.newton_euler import rnea

    q = sp.symbols("q1:4", real=True)
    qd = sp.symbols("qd1:4", real=True)
    qdd = sp.symbols("qdd1:4", real=True)
    p = sp.symbols(" ".join(PARAM_NAMES), real=True)
    a1, a2, a3, d1, g = p[:5]
    inertial = _symbolic_inertial(p)
    offsets = (0, -sp.pi / 2, sp.pi / 2)
    tau_acc = rnea((a1, a2, a3, d1), inertial, q, (0, 0, 0), qdd, 0, sp.sin, sp.cos, theta_offset=offsets)
    mass = [[sp.expand(sp.diff(tau_acc[i], qdd[j])) for j in range(3)] for i in range(3)]
    # M is symmetric: build it from the upper triangle so the generated matrix is exactly symmetric.
    mass = [[mass[min(i, j)][max(i, j)] for j in range(3)] for i in range(3)]
    grav = rnea((a1, a2, a3, d1), inertial, q, (0, 0, 0), (0, 0, 0), g, sp.sin, sp.cos, theta_offset=offsets)
    grav = [sp.expand(v) for v in grav]
    dm = [[[sp.diff(mass[i][j], q[k]) for k in range(3)] for j in range(3)] for i in range(3)]
    cor = [
        [
            sp.expand(sum(sp.Rational(1, 2) * (dm[k][j][i] + dm[k][i][j] - dm[i][j][k]) * qd[i] for i in range(3)))
            for j in range(3)
        ]
        for k in range(3)
    ]
    return sp, q, qd, p, mass, cor, grav


def rnea_bias(sp, q, qd, p):
    """``C(q, qd) qd + G(q)`` as the recursion computes it (qdd = 0), symbolically."""
    from irb140.model.newton_euler import rnea

    a1, a2, a3, d1, g = p[:5]
    offsets = (0, -sp.pi / 2, sp.pi / 2)
    return rnea((a1, a2, a3, d1), _symbolic_inertial(p), q, qd, (0, 0, 0), g, sp.sin, sp.cos, theta_offset=offsets)


def _function(sp, name: str, doc: str, args: str, unpack: list[str], exprs, shape) -> str:
    if shape == "matrix":
        flat = [e for row in exprs for e in row]
    elif shape == "matrix+vector":
        flat = [e for row in exprs[0] for e in row] + list(exprs[1])
    else:
        flat = list(exprs)
    subs, reduced = sp.cse(flat, symbols=sp.numbered_symbols("x"), optimizations="basic")
    # cos and sin are arguments (math's by default) so that numpy's can be passed for arrays.
    lines = [f"def {name}({args}, cos=cos, sin=sin):", f'    """{doc}"""']
    lines += [f"    {line}" for line in unpack]
    for sym, expr in subs:
        lines.append(f"    {sym} = {sp.pycode(expr, fully_qualified_modules=False)}")
    out = [sp.pycode(e, fully_qualified_modules=False) for e in reduced]
    if shape in ("matrix", "matrix+vector"):
        rows = [f"({out[3 * r]}, {out[3 * r + 1]}, {out[3 * r + 2]})" for r in range(3)]
        lines.append("    return (")
        if shape == "matrix":
            lines += [f"        {row}," for row in rows]
        else:
            lines.append("        (")
            lines += [f"            {row}," for row in rows]
            lines.append("        ),")
            lines.append(f"        ({out[9]}, {out[10]}, {out[11]}),")
        lines.append("    )")
    else:
        lines.append(f"    return ({out[0]}, {out[1]}, {out[2]})")
    return "\n".join(lines) + "\n"


def _trig_polynomial(sp, q, expr, gens):
    """``expr`` as a polynomial in ``cos q2, sin q2, cos q3, sin q3`` and ``gens`` whose
    coefficients depend on the parameters only, reduced by ``sin^2 = 1 - cos^2``: a dict
    from exponent tuples (C2, S2, C3, S3, *gens) to coefficients."""
    c2, s2, c3, s3 = sp.symbols("C2 S2 C3 S3")
    trig = {sp.cos(q[1]): c2, sp.sin(q[1]): s2, sp.cos(q[2]): c3, sp.sin(q[2]): s3}
    e = sp.expand(sp.expand(expr).subs(trig))
    if e.has(*q):
        raise RuntimeError(f"the dynamics depend on the joint angles other than through q2, q3: {e.free_symbols}")
    out: dict = {}
    work = list(sp.Poly(e, c2, s2, c3, s3, *gens).terms())
    while work:
        mon, coef = work.pop()
        for sin_at in (1, 3):  # S^2 = 1 - C^2
            if mon[sin_at] >= 2:
                lower = list(mon)
                lower[sin_at] -= 2
                raised = list(lower)
                raised[sin_at - 1] += 2
                work += [(tuple(lower), coef), (tuple(raised), -coef)]
                break
        else:
            out[mon] = sp.expand(out.get(mon, 0) + coef)
    return {m: c for m, c in out.items() if c != 0}


def _hoisted(sp, q, p, named_exprs, gens):
    """Split expressions into parameter-only constants and the code that combines them.

    Returns the constants (sympy expressions in ``p``, in a fixed order) and, per name, the
    expressions rewritten with symbols ``k0, k1, ...`` for the constants, each a sum over its
    product of ``gens`` of a Horner form in the sines and cosines.
    """
    c2, s2, c3, s3 = sp.symbols("C2 S2 C3 S3")
    polys = {name: [_trig_polynomial(sp, q, e, gens) for e in exprs] for name, exprs in named_exprs.items()}
    constants = sorted({c for ps in polys.values() for d in ps for c in d.values()}, key=sp.default_sort_key)
    ks = sp.symbols(f"k0:{len(constants)}")
    symbol_of = dict(zip(constants, ks))
    rewritten = {}
    for name, ps in polys.items():
        out = []
        for d in ps:
            groups: dict = {}
            for mon, coef in d.items():
                angle = c2 ** mon[0] * s2 ** mon[1] * c3 ** mon[2] * s3 ** mon[3]
                rest = sp.Mul(*[g**e for g, e in zip(gens, mon[4:])])
                groups[rest] = groups.get(rest, 0) + symbol_of[coef] * angle
            out.append(
                sp.Add(
                    *[
                        rest * sp.horner(g, c2, s2, c3, s3)
                        for rest, g in sorted(groups.items(), key=lambda kv: sp.default_sort_key(kv[0]))
                    ]
                )
            )
        rewritten[name] = out
    return constants, ks, rewritten


HOISTED_DOC = """
# The hot paths (the plant's integrator, the controller's law) use the forms below: every
# parameter-only product folded into the constants ``k = hoisted_constants(p)``, computed once
# per parameter set, and the rest a polynomial in cos/sin of q2, q3 (the joint angle q1 does not
# enter M, C, G: the arm turns about the vertical). Same values as the functions above to rounding.
"""


def _hoisted_model(sp, q, qd, p, mass, cor, grav):
    """The hoisted constants, their symbols and the rewritten ``mb`` (M's upper triangle row by
    row, then the bias) and ``torque`` expressions, shared by the Python and the C emitters."""
    w = sp.symbols("w1:4", real=True)
    a = sp.symbols("dd1:4", real=True)  # not a1..a3: those are link lengths
    bias = [sum(cor[i][j] * qd[j] for j in range(3)) + grav[i] for i in range(3)]
    torque = [sum(mass[i][j] * a[j] + cor[i][j] * w[j] for j in range(3)) + grav[i] for i in range(3)]
    upper = [mass[i][j] for i in range(3) for j in range(i, 3)]
    return _hoisted(sp, q, p, {"mb": upper + bias, "torque": torque}, (*qd, *w, *a))


def _hoisted_functions(sp, q, qd, p, mass, cor, grav, hoisted=None) -> str:
    """Text of ``hoisted_constants``, ``mass_matrix_and_bias_k`` and ``torque_k``."""
    constants, ks, rewritten = hoisted or _hoisted_model(sp, q, qd, p, mass, cor, grav)

    def body(exprs):
        """The shared subexpressions as assignment lines, and the expressions' code."""
        subs, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
        return [f"    {sym} = {sp.pycode(e, fully_qualified_modules=False)}" for sym, e in subs], [
            sp.pycode(e, fully_qualified_modules=False) for e in reduced
        ]

    code, o = body(constants)
    lines = (
        [
            HOISTED_DOC,
            "",
            "def hoisted_constants(p):",
            '    """The parameter-only constants of ``mass_matrix_and_bias_k`` and ``torque_k``',
            '    (a tuple of float, SI units of their terms) from the 35-number vector ``p``."""',
            f"    ({', '.join(PARAM_NAMES)}) = p",
        ]
        + code
        + ["    return ("]
        + [f"        {e}," for e in o]
        + ["    )"]
    )
    unpack_k = f"    ({', '.join(map(str, ks))},) = k"
    angles = ["    C2 = cos(q[1])", "    S2 = sin(q[1])", "    C3 = cos(q[2])", "    S3 = sin(q[2])"]

    code, o = body(rewritten["mb"])
    lines += (
        [
            "",
            "",
            "def mass_matrix_and_bias_k(q, qd, k, cos=cos, sin=sin):",
            '    """``mass_matrix_and_bias`` from the constants ``k = hoisted_constants(p)``."""',
            "    qd1, qd2, qd3 = qd",
            unpack_k,
        ]
        + angles
        + code
    )
    lines += [
        "    return (",
        f"        (({o[0]}, {o[1]}, {o[2]}), ({o[1]}, {o[3]}, {o[4]}), ({o[2]}, {o[4]}, {o[5]})),",
        f"        ({o[6]}, {o[7]}, {o[8]}),",
        "    )",
    ]
    code, o = body(rewritten["torque"])
    lines += (
        [
            "",
            "",
            "def torque_k(q, qd, w, a, k, cos=cos, sin=sin):",
            '    """``M(q) a + C(q, qd) w + G(q)`` (N m) from the constants ``k = hoisted_constants(p)``',
            '    (``a`` in rad/s^2, ``w`` in rad/s)."""',
            "    qd1, qd2, qd3 = qd",
            "    w1, w2, w3 = w",
            "    dd1, dd2, dd3 = a",
            unpack_k,
        ]
        + angles
        + code
    )
    lines.append(f"    return ({o[0]}, {o[1]}, {o[2]})")
    return "\n".join(lines) + "\n"


C_HEADER = """/* M(q), the bias C(q, qd) qd + G(q) and the inverse-dynamics torque of the 3-DOF IRB140, in C.

   GENERATED FILE, DO NOT EDIT. Regenerate with `python -m irb140.model.dynamics_codegen`
   (the same sympy expressions as mass_matrix_and_bias_k and torque_k in dynamics_generated.py,
   from the recursive Newton-Euler algorithm in newton_euler.py; sympy {version}).

   p: the 35 numbers of RobotParameters.dynamic_vector(); k: the {n} constants
   irb140_hoisted_constants makes of them (RobotParameters.hoisted_vector()); q, qd, w (rad, rad/s)
   and a (rad/s^2): 3 doubles each. Included by the numeric core (src/irb140/core). */

#ifndef IRB140_DYNAMICS_GENERATED_H
#define IRB140_DYNAMICS_GENERATED_H

#include <math.h>

#define IRB140_HOISTED {n}

/* The functions, in the one file that defines IRB140_DYNAMICS_IMPLEMENTATION before including
   this header (robot.c); the others see the number of constants only. */
#ifdef IRB140_DYNAMICS_IMPLEMENTATION
"""


def _c_function(sp, ks, name: str, doc: str, args: str, unpack: list[str], exprs, outputs: list[str]) -> str:
    """A C function assigning ``exprs`` to ``outputs``, with the shared subexpressions as locals."""
    subs, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    used = set().union(*(e.free_symbols for _, e in subs), *(e.free_symbols for e in reduced))
    index = {k: i for i, k in enumerate(ks)}
    lines = [f"/* {doc} */", f"static void {name}({args})", "{"]
    lines += [f"    {line}" for line in unpack]
    lines += [f"    const double {k} = k[{index[k]}];" for k in ks if k in used]
    lines += ["    const double C2 = cos(q[1]), S2 = sin(q[1]), C3 = cos(q[2]), S3 = sin(q[2]);"]
    lines += [f"    const double {sym} = {sp.ccode(e)};" for sym, e in subs]
    lines += [f"    {out} = {sp.ccode(e)};" for out, e in zip(outputs, reduced)]
    return "\n".join(lines + ["}"]) + "\n"


def generate_c() -> str:
    """Text of the generated C header (the dynamics of the numeric core, src/irb140/core).

    Returns
    -------
    str
        C source of ``dynamics_generated.h``.
    """
    sp, q, qd, p, mass, cor, grav = _symbolic_model()
    constants, ks, rewritten = _hoisted_model(sp, q, qd, p, mass, cor, grav)
    text = C_HEADER.format(version=sp.__version__, n=len(ks))
    subs, reduced = sp.cse(constants, symbols=sp.numbered_symbols("x"), optimizations="basic")
    names = [str(name) for name in PARAM_NAMES]
    text += "\n/* k = the hoisted constants of the 35 parameters p (a1, a2, a3, d1, g, then per link m, c, I) */\n"
    text += "static void irb140_hoisted_constants(const double *p, double *k)\n{\n"
    used = set().union(*(e.free_symbols for _, e in subs), *(e.free_symbols for e in reduced))
    text += "".join(
        f"    const double {name} = p[{i}];\n" for i, name in enumerate(names) if name in {str(s) for s in used}
    )
    text += "".join(f"    const double {sym} = {sp.ccode(e)};\n" for sym, e in subs)
    text += "".join(f"    k[{i}] = {sp.ccode(e)};\n" for i, e in enumerate(reduced))
    text += "}\n"
    text += "\n" + _c_function(
        sp,
        ks,
        "irb140_mass_matrix_and_bias_k",
        "m = the upper triangle of M(q) row by row, (m11, m12, m13, m22, m23, m33) (kg m^2); "
        "b = C(q, qd) qd + G(q) (N m)",
        "const double *k, const double *q, const double *qd, double *m, double *b",
        ["const double qd1 = qd[0], qd2 = qd[1], qd3 = qd[2];"],
        rewritten["mb"],
        [f"m[{i}]" for i in range(6)] + [f"b[{i}]" for i in range(3)],
    )
    text += "\n" + _c_function(
        sp,
        ks,
        "irb140_torque_k",
        "tau = M(q) a + C(q, qd) w + G(q) (N m)",
        "const double *k, const double *q, const double *qd, const double *w, const double *a, double *tau",
        [
            "const double qd1 = qd[0], qd2 = qd[1], qd3 = qd[2];",
            "const double w1 = w[0], w2 = w[1], w3 = w[2];",
            "const double dd1 = a[0], dd2 = a[1], dd3 = a[2];",
        ],
        rewritten["torque"],
        [f"tau[{i}]" for i in range(3)],
    )
    return text + "\n#endif /* IRB140_DYNAMICS_IMPLEMENTATION */\n\n#endif\n"


def generate() -> str:
    """Text of the generated module.

    Returns
    -------
    str
        Python source of :mod:`irb140.model.dynamics_generated`.
    """
    sp, q, qd, p, mass, cor, grav = _symbolic_model()
    unpack_q = ["q1, q2, q3 = q"]
    unpack_qd = ["qd1, qd2, qd3 = qd"]
    unpack_p = [f"({', '.join(PARAM_NAMES)}) = p"]
    text = HEADER.format(version=sp.__version__)
    text += "\n" + _function(
        sp, "mass_matrix", "Joint-space inertia matrix M(q) (kg m^2).", "q, p", unpack_q + unpack_p, mass, "matrix"
    )
    text += "\n\n" + _function(
        sp,
        "coriolis_matrix",
        "Christoffel-consistent Coriolis/centrifugal matrix C(q, qd) (kg m^2/s).",
        "q, qd, p",
        unpack_q + unpack_qd + unpack_p,
        cor,
        "matrix",
    )
    text += "\n\n" + _function(
        sp, "gravity", "Gravity torques G(q) (N m).", "q, p", unpack_q + unpack_p, grav, "vector"
    )
    # The bias straight from the recursion (qdd = 0), not expanded: the nested form is the cheap one.
    bias = rnea_bias(sp, q, qd, p)
    text += "\n\n" + _function(
        sp,
        "mass_matrix_and_bias",
        "M(q) (kg m^2) and the bias C(q, qd) qd + G(q) (N m), sharing subexpressions.",
        "q, qd, p",
        unpack_q + unpack_qd + unpack_p,
        (mass, bias),
        "matrix+vector",
    )
    text += "\n" + _hoisted_functions(sp, q, qd, p, mass, cor, grav)
    return text


def main(argv: list[str] | None = None) -> int:
    """Write (or with ``--check`` compare) the generated module."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the committed file is stale")
    args = parser.parse_args(argv)
    texts = {OUTPUT: generate(), C_OUTPUT: generate_c()}
    if args.check:
        stale = [path for path, text in texts.items() if (path.read_text() if path.exists() else "") != text]
        for path in stale:
            print(f"{path} is stale: run python -m irb140.model.dynamics_codegen", file=sys.stderr)
        return 1 if stale else 0
    for path, text in texts.items():
        path.write_text(text)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
