"""``irb140 gains SCENARIO.toml [--timing T] [--delay-steps D] [--controller C] [--json]``: the feedback
design and its stability.

Prints the discrete-LQR gains, the closed-loop poles of the design, and the
largest spectral radius, along the scenario's paths, of the sampled loop
linearised with the full coupled M(q) (:mod:`irb140.control.stability`), for the
loop's delay as declared (the master's timing and the measurement's delay) and
with one undeclared sample more.
"""

from __future__ import annotations

import argparse

from irb140.cli.output import print_json, table
from irb140.control.controllers import MAX_DELAY_STEPS, TIMINGS


def add_parser(sub) -> None:
    """Register the ``gains`` command."""
    p = sub.add_parser("gains", help="feedback gains (discrete LQR), poles and spectral radii along the path")
    p.add_argument("scenario", help="scenario file (TOML): the paths along which the loop is checked")
    p.add_argument(
        "--controller",
        choices=("orbital", "pd"),
        default="orbital",
        help="orbital: inertia-shaped design of (5.9); pd: constant diagonal gains",
    )
    p.add_argument(
        "--timing",
        choices=TIMINGS,
        default="gauss-seidel",
        help="master timing the orbital design is for (jacobi: the torque acts one step later)",
    )
    p.add_argument(
        "--delay-steps",
        type=int,
        default=0,
        metavar="D",
        help=f"samples by which the measurement is late (0-{MAX_DELAY_STEPS}; orbital)",
    )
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
    from irb140.control.gains import DEFAULT_WEIGHTS, Weights, delay_scale, feedback_design, pd_gains_for_plan
    from irb140.control.stability import along_plan, orbital_law, pd_law
    from irb140.errors import IRB140Error
    from irb140.model.parameters import SAMPLE_TIME
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario

    if not 0 <= args.delay_steps <= MAX_DELAY_STEPS:
        raise IRB140Error(
            f"--delay-steps {args.delay_steps}: must be a whole number of samples from 0 to {MAX_DELAY_STEPS}"
        )
    planned = plan(load_scenario(args.scenario))
    params = planned.segments[0].joint_path.params
    timing, delay = (args.timing, args.delay_steps) if args.controller == "orbital" else ("gauss-seidel", 0)
    if args.controller == "orbital":
        given = any(getattr(args, k) is not None for k in ("y_max", "yd_max", "xi_max", "a_max"))
        weights = _weights(args, DEFAULT_WEIGHTS) if given else None
        design = feedback_design(SAMPLE_TIME, weights, timing=timing, delay_steps=delay)
        weights = design.weights
        law = orbital_law(params, design.gains, SAMPLE_TIME)
        g = design.gains
        gains = {
            "wp_per_s2": list(g.wp),
            "wd_per_s": list(g.wd),
            "wi_per_s3": list(g.wi),
            "integral_max_rad_s2": g.integral_max,
            "tangential_max_m_s2": g.tangential_max,
        }
        poles = [complex(z) for z in design.poles]
        described = "inertia-shaped discrete LQR (Kp = M^(q) Lp, Kd = M^(q) Ld, Ki = M^(q) Li)"
        unit = {
            "timing": TIMINGS.index(g.timing),
            "delay_steps": g.delay_steps,
            "integral_max": g.integral_max,
            "tangential_max": g.tangential_max,
            "position_filter": g.position_filter,
        }
        unit |= {f"{n}{i + 1}": getattr(g, n)[i] for n in ("wp", "wd", "wi") for i in range(3)}
        slowed_by = None if given else delay_scale(SAMPLE_TIME, g.loop_delay)
    else:
        weights = _weights(args, Weights())
        design = pd_gains_for_plan(planned, SAMPLE_TIME, weights)
        law = pd_law(params, design.gains)
        gains = {
            "kp_Nm_per_rad": list(design.gains.kp),
            "kd_Nms_per_rad": list(design.gains.kd),
            "design_inertia_kg_m2": list(design.inertia),
        }
        poles = [complex(z) for pair in design.poles for z in pair]
        described = "per-joint discrete LQR on scaled mean inertias, checked along the path"
        unit = {f"{n}{i + 1}": getattr(design.gains, n)[i] for n in ("kp", "kd") for i in range(3)}
        slowed_by = None
    declared = along_plan(planned, law, SAMPLE_TIME, timing, samples=args.samples, delay=delay)
    more = along_plan(planned, law, SAMPLE_TIME, timing, samples=args.samples, delay=delay + 1)
    data = {
        "controller": args.controller,
        "timing": timing,
        "delay_steps": delay,
        "loop_delay_steps": TIMINGS.index(timing) + delay,
        "sample_time_s": SAMPLE_TIME,
        "weights": vars(weights),
        "time_scale": slowed_by,
        "gains": gains,
        "unit_parameters": unit,
        "design_poles_z": [[p.real, p.imag] for p in poles],
        "design_max_abs_pole": max(abs(p) for p in poles),
        "max_spectral_radius": declared.max_radius,
        "max_spectral_radius_at": {"segment": declared.worst[0], "s": declared.worst[1]},
        "max_spectral_radius_one_sample_more": more.max_radius,
        "max_spectral_radius_one_sample_more_at": {"segment": more.worst[0], "s": more.worst[1]},
    }
    if args.json:
        print_json(data)
        return 0
    print(
        f"{described}, {SAMPLE_TIME * 1000:.0f} ms zero-order hold, designed for {timing} timing"
        + (f" and {delay} sample(s) of measurement delay" if args.controller == "orbital" else "")
        + (f" (the default weights slowed by {slowed_by:.3f})" if slowed_by is not None else "")
    )
    rows = [
        [k, ", ".join(f"{v:.6g}" for v in val) if isinstance(val, list) else f"{val:.6g}"] for k, val in gains.items()
    ]
    print(table(["gain", "joints 1, 2, 3"], rows))
    print(f"design poles |z|: {', '.join(f'{abs(p):.4f}' for p in poles)}")
    loop = data["loop_delay_steps"]
    print(
        table(
            ["loop delay", "max spectral radius along the path", "at (segment, s)"],
            [
                [
                    f"{loop} sample(s), as declared",
                    f"{declared.max_radius:.4f}",
                    f"{declared.worst[0]}, {declared.worst[1]:.4f}",
                ],
                [
                    f"{loop + 1} sample(s), one undeclared",
                    f"{more.max_radius:.4f}",
                    f"{more.worst[0]}, {more.worst[1]:.4f}",
                ],
            ],
        )
    )
    return 0
