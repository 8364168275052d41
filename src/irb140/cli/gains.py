"""``irb140 gains SCENARIO.toml [--timing T] [--controller C] [--json]``: the feedback design and its stability.

Prints the discrete-LQR gains, the closed-loop poles of the design, and the
largest spectral radius, along the scenario's paths, of the sampled loop
linearised with the full coupled M(q) (:mod:`irb140.control.stability`), for
Gauss–Seidel timing and with the one-step delay of a Jacobi master.
"""

from __future__ import annotations

import argparse

from irb140.control.controllers import TIMINGS
from irb140.cli.output import print_json, table


def add_parser(sub) -> None:
    """Register the ``gains`` command."""
    p = sub.add_parser("gains", help="feedback gains (discrete LQR), poles and spectral radii along the path")
    p.add_argument("scenario", help="scenario file (TOML): the paths along which the loop is checked")
    p.add_argument("--controller", choices=("orbital", "pd"), default="orbital",
                   help="orbital: inertia-shaped design of (5.9); pd: constant diagonal gains")
    p.add_argument("--timing", choices=TIMINGS, default="gauss-seidel",
                   help="master timing the orbital design is for (jacobi: the torque acts one step later)")
    p.add_argument("--y-max", type=float, default=None, help="Bryson weight: position error, rad")
    p.add_argument("--yd-max", type=float, default=None, help="Bryson weight: velocity error, rad/s")
    p.add_argument("--xi-max", type=float, default=None, help="Bryson weight: integral of the error, rad s (orbital)")
    p.add_argument("--a-max", type=float, default=None, help="Bryson weight: feedback acceleration, rad/s^2 (orbital)")
    p.add_argument("--tau-max", type=float, default=None, help="Bryson weight: feedback torque, N m (pd)")
    p.add_argument("--samples", type=int, default=61, help="points per segment where the loop is linearised")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def _weights(args: argparse.Namespace, default):
    values = {k: getattr(args, k) for k in vars(default) if getattr(args, k, None) is not None}
    return type(default)(**(vars(default) | values))


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from irb140.control.gains import DEFAULT_WEIGHTS, Weights, feedback_design, pd_gains_for_plan
    from irb140.model.parameters import SAMPLE_TIME
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario
    from irb140.control.stability import along_plan, orbital_law, pd_law

    planned = plan(load_scenario(args.scenario))
    params = planned.segments[0].joint_path.params
    if args.controller == "orbital":
        weights = _weights(args, DEFAULT_WEIGHTS[args.timing])
        design = feedback_design(SAMPLE_TIME, weights, timing=args.timing)
        law = orbital_law(params, design.gains, SAMPLE_TIME)
        g = design.gains
        gains = {"wp_per_s2": list(g.wp), "wd_per_s": list(g.wd), "wi_per_s3": list(g.wi), "wu": list(g.wu),
                 "integral_max_rad_s2": g.integral_max, "tangential_max_m_s2": g.tangential_max}
        poles = [complex(z) for z in design.poles]
        described = "inertia-shaped discrete LQR (Kp = M^(q) Lp, Kd = M^(q) Ld, Ki = M^(q) Li)"
        unit = {"timing": g.timing, "integral_max": g.integral_max, "tangential_max": g.tangential_max,
                "position_filter": g.position_filter}
        unit |= {f"{n}{i + 1}": getattr(g, n)[i] for n in ("wp", "wd", "wi", "wu") for i in range(3)}
    else:
        weights = _weights(args, Weights())
        design = pd_gains_for_plan(planned, SAMPLE_TIME, weights)
        law = pd_law(params, design.gains)
        gains = {"kp_Nm_per_rad": list(design.gains.kp), "kd_Nms_per_rad": list(design.gains.kd),
                 "design_inertia_kg_m2": list(design.inertia)}
        poles = [complex(z) for pair in design.poles for z in pair]
        described = "per-joint discrete LQR on scaled mean inertias, checked along the path"
        unit = {f"{n}{i + 1}": getattr(design.gains, n)[i] for n in ("kp", "kd") for i in range(3)}
    gs = along_plan(planned, law, SAMPLE_TIME, "gauss-seidel", samples=args.samples)
    jac = along_plan(planned, law, SAMPLE_TIME, "jacobi", samples=args.samples)
    data = {
        "controller": args.controller,
        "timing": args.timing if args.controller == "orbital" else "gauss-seidel",
        "sample_time_s": SAMPLE_TIME,
        "weights": vars(weights),
        "gains": gains,
        "unit_parameters": unit,
        "design_poles_z": [[p.real, p.imag] for p in poles],
        "design_max_abs_pole": max(abs(p) for p in poles),
        "max_spectral_radius": gs.max_radius,
        "max_spectral_radius_at": {"segment": gs.worst[0], "s": gs.worst[1]},
        "max_spectral_radius_jacobi": jac.max_radius,
        "max_spectral_radius_jacobi_at": {"segment": jac.worst[0], "s": jac.worst[1]},
    }
    if args.json:
        print_json(data)
        return 0
    print(f"{described}, {SAMPLE_TIME * 1000:.0f} ms zero-order hold, designed for {data['timing']} timing")
    rows = [[k, ", ".join(f"{v:.6g}" for v in val) if isinstance(val, list) else f"{val:.6g}"] for k, val in gains.items()]
    print(table(["gain", "joints 1, 2, 3"], rows))
    print(f"design poles |z|: {', '.join(f'{abs(p):.4f}' for p in poles)}")
    print(table(["timing", "max spectral radius along the path", "at (segment, s)"], [
        ["gauss-seidel", f"{gs.max_radius:.4f}", f"{gs.worst[0]}, {gs.worst[1]:.4f}"],
        ["jacobi (one step of delay)", f"{jac.max_radius:.4f}", f"{jac.worst[0]}, {jac.worst[1]:.4f}"],
    ]))
    return 0
