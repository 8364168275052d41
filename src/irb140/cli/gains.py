"""``irb140 gains SCENARIO.toml [--json]``: the controller gains (discrete LQR) and closed-loop poles."""

from __future__ import annotations

import argparse

from ..gains import Weights, gains_for_plan
from ..parameters import SAMPLE_TIME
from ..planning import plan
from ..scenario import load_scenario
from .output import print_json, table


def add_parser(sub) -> None:
    """Register the ``gains`` command."""
    p = sub.add_parser("gains", help="LQR gains of the orbital controller and its closed-loop poles")
    p.add_argument("scenario", help="scenario file (TOML); the design uses the mean inertia along its paths")
    p.add_argument("--y-max", type=float, default=Weights.y_max, help="Bryson weight: position error, rad")
    p.add_argument("--yd-max", type=float, default=Weights.yd_max, help="Bryson weight: velocity error, rad/s")
    p.add_argument("--tau-max", type=float, default=Weights.tau_max, help="Bryson weight: torque, N m")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    design = gains_for_plan(plan(load_scenario(args.scenario)), SAMPLE_TIME, Weights(args.y_max, args.yd_max, args.tau_max))
    cont = design.continuous_poles()
    joints = []
    for i in range(3):
        z = design.poles[i]
        joints.append({
            "joint": i + 1,
            "design_inertia_kg_m2": design.inertia[i],
            "kp_Nm_per_rad": design.gains.kp[i],
            "kd_Nms_per_rad": design.gains.kd[i],
            "poles_z": [[p.real, p.imag] for p in z],
            "poles_abs_z": [abs(p) for p in z],
            "poles_s": [[p.real, p.imag] for p in cont[i]],
            "damping": [-p.real / abs(p) if abs(p) else 1.0 for p in cont[i]],
            "natural_frequency_rad_s": [abs(p) for p in cont[i]],
        })
    if args.json:
        print_json({"sample_time_s": SAMPLE_TIME, "weights": vars(Weights(args.y_max, args.yd_max, args.tau_max)), "joints": joints})
        return 0
    rows = []
    for j in joints:
        z = design.poles[j["joint"] - 1]
        rows.append([j["joint"], f"{j['design_inertia_kg_m2']:.4f}", f"{j['kp_Nm_per_rad']:.1f}", f"{j['kd_Nms_per_rad']:.2f}",
                     ", ".join(f"{p.real:.4f}{p.imag:+.4f}j" for p in z),
                     f"{max(abs(p) for p in z):.4f}", f"{j['natural_frequency_rad_s'][0]:.1f}", f"{j['damping'][0]:.3f}"])
    print(f"discrete LQR at {SAMPLE_TIME * 1000:.0f} ms (zero-order hold), per joint m y'' = u")
    print(table(["joint", "m (kg m^2)", "Kp (N m/rad)", "Kd (N m s/rad)", "closed-loop poles z", "|z| max", "wn (rad/s)", "zeta"], rows))
    return 0
