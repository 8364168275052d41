"""``irb140 simulate SCENARIO.toml|FILE.ssp --out DIR``: the closed loop through the FMUs (or in-process).

A scenario file is planned and its closed loop built from the options; an SSP
package (``irb140 export-ssp``) brings its own system, which runs as it is.

Writes ``results.csv``, ``summary.json``, the figures (``joints.png``, ``errors.png``,
``task_space.png``) and, with ``--animate``, ``motion.gif``.

Exit codes: 0 the motion completed, 1 it failed (tracking, not reached, joint
limit), 2 bad input, 3 the run diverged or a unit failed. Whatever was
recorded is written in every case.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

from irb140.cli.output import output_dir, print_json, table


def add_parser(sub) -> None:
    """Register the ``simulate`` command."""
    p = sub.add_parser("simulate", help="closed-loop co-simulation of a scenario at 4 ms")
    p.add_argument("scenario", help="scenario file (TOML), or an SSP package (.ssp) written by export-ssp")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for results.csv, figures and summary.json")
    p.add_argument(
        "--engine",
        choices=("fmu", "direct"),
        default="fmu",
        help="fmu: the FMUs through fmpy (default); direct: the same units in-process",
    )
    add_loop_options(p)
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument(
        "--animate",
        action="store_true",
        help="also write motion.gif: the arm's three links following the path, with the tool's trace (3-D)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute, parser=p)


#: The loop options' defaults (None in the parser, so that an option given with its default value is
#: still seen as given: an .ssp package refuses every loop option).
LOOP_DEFAULTS = {
    "mode": "gauss-seidel",
    "controller": "orbital",
    "initial_velocity": "rest",
    "model_scale": 1.0,
    "gain_scale": 1.0,
}


def add_loop_options(p, mode_default: str = "gauss-seidel") -> None:
    """The closed-loop options ``simulate`` and ``export-ssp`` share."""
    p.add_argument(
        "--mode",
        choices=("gauss-seidel", "jacobi"),
        default=None,
        help="master timing: Gauss-Seidel (units in dependency order) or Jacobi (every unit reads the "
        f"previous step's values); the gains are designed for it (default {mode_default})",
    )
    p.add_argument(
        "--controller",
        choices=("orbital", "pd"),
        default=None,
        help="orbital: the thesis's (5.9), default; pd: PD with gravity compensation (2.32)",
    )
    p.add_argument(
        "--initial-velocity",
        choices=("rest", "reference"),
        default=None,
        help="start at rest (thesis, default) or with the reference velocity",
    )
    p.add_argument("--no-friction", action="store_true", help="no friction in the plant (nor compensation)")
    p.add_argument("--model-scale", type=float, default=None, help="scale on the controller's model (mismatch; 1)")
    p.add_argument("--gain-scale", type=float, default=None, help="scale on the feedback gains (1)")
    p.add_argument("--stop-time", type=float, default=None, help="s (default: 2 x planned period + 1 s)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="UNIT.NAME=VALUE",
        dest="overrides",
        help="a parameter of a unit, e.g. plant.payload=6 or sensor.noise_q=1e-4 (repeatable; "
        "any sensor parameter adds the sensor unit)",
    )
    p.add_argument("--fmu-dir", default=None, help="where FMUs are built/reused (default: user cache)")
    p.add_argument(
        "--native",
        action="store_true",
        help="the native units: the numeric core and the FMI layer, no Python at run time (linux64 and, "
        "with mingw-w64, win64 binaries); the trajectory unit carries the plan made here",
    )
    p.set_defaults(mode_default=mode_default)


def given_loop_options(args: argparse.Namespace) -> list[str]:
    """The loop options given on the command line (their flags)."""
    flags = {
        "mode": "--mode",
        "controller": "--controller",
        "initial_velocity": "--initial-velocity",
        "model_scale": "--model-scale",
        "gain_scale": "--gain-scale",
        "stop_time": "--stop-time",
        "fmu_dir": "--fmu-dir",
    }
    out = [flag for key, flag in flags.items() if getattr(args, key, None) is not None]
    if getattr(args, "no_friction", False):
        out.append("--no-friction")
    if getattr(args, "native", False):
        out.append("--native")
    if getattr(args, "overrides", None):
        out.append("--set")
    return out


def loop_options(args: argparse.Namespace, engine: str | None = None):
    """:class:`irb140.cosim.SimOptions` from the shared options."""
    from irb140.cosim import SimOptions, parse_override

    def value(key):
        got = getattr(args, key)
        return got if got is not None else LOOP_DEFAULTS[key]

    return SimOptions(
        engine=engine or args.engine,
        mode=args.mode or args.mode_default,
        controller=value("controller"),
        initial_velocity=value("initial_velocity"),
        friction=not args.no_friction,
        model_scale=value("model_scale"),
        gain_scale=value("gain_scale"),
        stop_time=args.stop_time,
        overrides=tuple(parse_override(text) for text in args.overrides),
        native=bool(args.native),
    )


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from irb140.runs import run_file, run_package

    if pathlib.Path(args.scenario).suffix.lower() == ".ssp":
        reject_loop_options(args)
        out = output_dir(args.out)
        run = run_package(args.scenario, args.engine)
    else:
        options = loop_options(args)
        out = output_dir(args.out)  # made before the run; a failure removes it (main)
        run = run_file(args.scenario, options, args.fmu_dir)
    return report(args, out, run.simulation, run.plan)


def report(args: argparse.Namespace, out: pathlib.Path, sim, planned) -> int:
    """Write a run's results, summary and figures, print its outcome; the exit code."""
    from irb140.cosim import EXIT_CODES, summary, write_results, write_summary

    scenario = planned.scenario
    write_results(out, sim)
    data = summary(sim, planned)
    write_summary(out, data)
    if not args.no_plots and len(sim.trace.time):
        from irb140.plotting import plot_simulation

        plot_simulation(sim.trace, planned.segments[0].joint_path.params, scenario.name, out)
    if getattr(args, "animate", False) and len(sim.trace.time):
        from irb140.plotting import animate_motion

        data["animation"] = str(
            animate_motion(sim.trace, planned.segments[0].joint_path.params, planned, out / "motion.gif")
        )
        write_summary(out, data)
    if args.json:
        print_json(data)
    else:
        print(f"scenario {scenario.name}: {data['status']}" + (f" ({data['message']})" if data["message"] else ""))
        rtf = data["real_time_factor"]
        print(
            f"{data['steps']} steps, {data['sim_time_s']:.3f} s simulated in {data['wall_time_s']:.3f} s"
            + (f", {rtf:.1f}x real time" if rtf else "")
            + f", engine {args.engine}, {data['mode']} master, "
            f"units {', '.join(data['units'])}"
        )
        rows = [
            [
                s["index"],
                s["path"],
                f"{s['planned_period_s']:.4f}",
                "-" if s["period_s"] is None or s["period_s"] != s["period_s"] else f"{s['period_s']:.4f}",
            ]
            for s in data["segments"]
        ]
        print(table(["seg", "path", "planned T (s)", "simulated T (s)"], rows))
        print(
            f"max joint error {data['max_joint_error_rad']:.3g} rad, max task error {data['max_task_error_m']:.3g} m, "
            f"peak |tau| {max(data['peak_torque_Nm']):.0f} N m"
        )
        print(f"results in {out}")
    code = EXIT_CODES[sim.status]
    if code:
        print(f"irb140 simulate: {data['status']}: {data['message']} (recorded samples kept in {out})", file=sys.stderr)
    return code


def reject_loop_options(args: argparse.Namespace) -> None:
    """A package fixes the system: refuse every loop option given (even at its default value).

    Raises
    ------
    IRB140Error
        Naming the first such option.
    """
    from irb140.runs import refuse_package_options

    refuse_package_options(given_loop_options(args))
