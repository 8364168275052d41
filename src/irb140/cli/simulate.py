"""``irb140 simulate SCENARIO.toml --out DIR``: the closed loop through the FMUs (or in-process)."""

from __future__ import annotations

import argparse
import pathlib
import sys

from ..planning import plan
from ..scenario import load_scenario
from .cosim import SimOptions, simulate, summary, write_results, write_summary
from .output import output_dir, print_json, table

#: Exit code of a run that stopped early (diverged or a unit failed); its results are kept.
EXIT_INCOMPLETE = 3


def add_parser(sub) -> None:
    """Register the ``simulate`` command."""
    p = sub.add_parser("simulate", help="closed-loop co-simulation of a scenario at 4 ms")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for results.csv, figures and summary.json")
    p.add_argument("--engine", choices=("fmu", "direct"), default="fmu",
                   help="fmu: the FMUs through fmpy (default); direct: the same units in-process")
    p.add_argument("--mode", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    p.add_argument("--controller", choices=("orbital", "pd"), default="orbital")
    p.add_argument("--initial-velocity", choices=("rest", "reference"), default="rest",
                   help="start at rest (thesis) or with the reference velocity")
    p.add_argument("--no-friction", action="store_true", help="no friction in the plant (nor compensation)")
    p.add_argument("--model-scale", type=float, default=1.0, help="scale on the controller's model (mismatch)")
    p.add_argument("--gain-scale", type=float, default=1.0, help="scale on the LQR feedback gains")
    p.add_argument("--stop-time", type=float, default=None, help="s (default: 2 x planned period + 1 s)")
    p.add_argument("--fmu-dir", default=None, help="where FMUs are built/reused (default: user cache)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    scenario = load_scenario(args.scenario)
    planned = plan(scenario)
    out = output_dir(args.out)
    options = SimOptions(
        engine=args.engine, mode=args.mode, controller=args.controller, initial_velocity=args.initial_velocity,
        friction=not args.no_friction, model_scale=args.model_scale, gain_scale=args.gain_scale,
        stop_time=args.stop_time,
    )
    text = pathlib.Path(args.scenario).read_text(encoding="utf-8")
    sim = simulate(text, planned, options, pathlib.Path(args.fmu_dir) if args.fmu_dir else None)
    write_results(out, sim)
    data = summary(sim, planned)
    write_summary(out, data)
    if not args.no_plots and len(sim.trace.time):
        from ..plotting import plot_simulation

        plot_simulation(sim.trace, planned.segments[0].joint_path.params, scenario.name, out)
    if args.json:
        print_json(data)
    else:
        print(f"scenario {scenario.name}: {'completed' if data['completed'] else 'INCOMPLETE'} "
              f"({data['steps']} steps, {data['sim_time_s']:.3f} s simulated in {data['wall_time_s']:.3f} s, "
              f"{data['real_time_factor']:.1f}x real time, engine {args.engine})")
        rows = [[s["index"], s["path"], f"{s['planned_period_s']:.4f}", f"{s['period_s']:.4f}"] for s in data["segments"]]
        print(table(["seg", "path", "planned T (s)", "simulated T (s)"], rows))
        print(f"max joint error {data['max_joint_error_rad']:.3g} rad, max task error {data['max_task_error_m']:.3g} m")
        if data["completed"] and not data["reached_end"]:
            print(f"the arm did not reach the end of the path within {data['sim_time_s']:.3f} s")
        print(f"results in {out}")
    if not data["completed"]:
        print(f"irb140 simulate: run incomplete: {data['message']} (recorded samples kept in {out})", file=sys.stderr)
        return EXIT_INCOMPLETE
    return 0
