"""``irb140 plan SCENARIO.toml [--json] [--plot FILE.png [--compare OTHER.toml]] [--strict]``.

Plans a scenario and checks it: periods, the largest ``h / sd_max`` and, for time-optimal
profiles, which limit binds where and the worst limit ratio on a grid ten times finer than the
planning grid. Exit code 0, or 1 with ``--strict`` when a profile exceeds a joint's velocity
bound or (an optimal one) any limit; 2 for bad input (including ``--compare`` without ``--plot``, or of
other paths).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from irb140.cli.output import print_json, table
from irb140.errors import IRB140Error

if TYPE_CHECKING:
    from irb140.planning.plans import Plan


def add_parser(sub) -> None:
    """Register the ``plan`` command."""
    p = sub.add_parser("plan", help="plan a scenario: periods and velocity-bound checks")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--plot", metavar="FILE.png", help="draw the bound curves and profiles (like Fig. 4.8)")
    p.add_argument(
        "--compare",
        metavar="OTHER.toml",
        help="with --plot: also draw the profiles of another scenario of the same paths",
    )
    p.add_argument(
        "--strict", action="store_true", help="exit 1 when any profile exceeds a velocity bound (for scripts)"
    )
    p.set_defaults(execute=execute)


def _optimal_report(seg, limits) -> dict:
    """Compute time, the binding constraint along s and the worst limit ratio (on a grid ten
    times finer than the planning grid) of an optimal segment."""
    import numpy as np

    from irb140.planning.topp.limit_ratios import binding_constraints, constraint_ratios

    prof = seg.segment.profile
    path_limits = prof.limits or limits.planned()
    runs = binding_constraints(seg.joint_path, prof, path_limits)
    dense = np.linspace(prof.s_start, prof.s_end, 10 * (len(prof.grid) - 1) + 1)
    worst = max(constraint_ratios(seg.joint_path, prof, path_limits, dense).values())
    return {
        "compute_time_s": prof.compute_time,
        "intervals": len(prof.grid) - 1,
        "binding": runs,
        "worst_limit_ratio": worst,
        "feasible": seg.bounds.feasible and worst <= 1.0,
    }


def plan_summary(result: Plan) -> dict:
    """JSON-ready summary of a plan."""
    limits = result.scenario.limits
    segments = [
        {
            "index": k,
            "path": seg.segment.path_label,
            "s_range": [seg.segment.s_start, seg.segment.s_end],
            "method": seg.segment.profile.method,
            "interpolant": getattr(seg.segment.profile, "interpolant", seg.segment.profile.method),
            "planned_period_s": seg.period,
            "max_bound_ratio": seg.bounds.max_ratio,
            "binding_joint": seg.bounds.joint,
            "at_s": seg.bounds.s,
            "feasible": seg.bounds.feasible,
        }
        | (_optimal_report(seg, limits) if seg.segment.profile.method == "optimal" else {})
        for k, seg in enumerate(result.segments)
    ]
    return {
        "scenario": result.scenario.name,
        "planned_period_s": result.period,
        "feasible": all(seg["feasible"] for seg in segments),
        "segments": segments,
    }


def _comparable(result: Plan, other: Plan, name: str, other_name: str) -> None:
    """Refuse a ``--compare`` plan whose segments are not on the same paths (nothing could be drawn)."""
    if len(other.segments) != len(result.segments):
        raise IRB140Error(
            f"--compare {other_name}: has {len(other.segments)} segments, {name} has {len(result.segments)}"
        )
    for k, (mine, theirs) in enumerate(zip(result.segments, other.segments)):
        a, b = mine.segment, theirs.segment
        if a.path != b.path or a.elbow != b.elbow:
            raise IRB140Error(
                f"--compare {other_name}: segment {k} is on path {b.path_label!r} (elbow {b.elbow}), "
                f"{name}'s on {a.path_label!r} (elbow {a.elbow}); compare profiles of the same path"
            )
        if min(a.s_end, b.s_end) <= max(a.s_start, b.s_start):
            raise IRB140Error(
                f"--compare {other_name}: segment {k} runs over [{b.s_start:.6g}, {b.s_end:.6g}], "
                f"which does not overlap {name}'s [{a.s_start:.6g}, {a.s_end:.6g}]"
            )


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario

    if args.compare and not args.plot:
        raise IRB140Error(f"--compare {args.compare}: needs --plot FILE.png (it only adds curves to the figure)")
    result = plan(load_scenario(args.scenario))
    other = None
    if args.compare:  # checked before anything is printed
        other = plan(load_scenario(args.compare))
        _comparable(result, other, args.scenario, args.compare)
    summary = plan_summary(result)
    if args.json:
        print_json(summary)
    else:
        rows = []
        for seg in summary["segments"]:
            verdict = "ok" if seg["feasible"] else f"EXCEEDS by {100 * (seg['max_bound_ratio'] - 1):.2f}%"
            rows.append(
                [
                    seg["index"],
                    seg["path"],
                    f"[{seg['s_range'][0]:.6g}, {seg['s_range'][1]:.6g}]",
                    f"{seg['planned_period_s']:.10g}",
                    f"{seg['max_bound_ratio']:.6f}",
                    seg["binding_joint"],
                    f"{seg['at_s']:.6g}",
                    verdict,
                ]
            )
        print(f"scenario {summary['scenario']}: planned period {summary['planned_period_s']:.10g} s")
        print(table(["seg", "path", "s range", "T (s)", "max h/sd_max", "joint", "at s", "bound"], rows))
        for seg in summary["segments"]:
            if "binding" in seg:
                parts = ", ".join(f"{r['constraint']} on [{r['s_from']:.4g}, {r['s_to']:.4g}]" for r in seg["binding"])
                print(
                    f"segment {seg['index']}: optimal profile on {seg['intervals']} intervals in "
                    f"{seg['compute_time_s'] * 1000:.1f} ms; binding: {parts}"
                )
    if args.plot:
        from irb140.plotting import plot_plan

        plot_plan(result, args.plot, compare=other)
    if args.strict and not summary["feasible"]:
        bad = next(s for s in summary["segments"] if not s["feasible"])
        if bad["max_bound_ratio"] > 1.0 + 1e-9:
            print(
                f"irb140 plan: --strict: segment {bad['index']} exceeds joint {bad['binding_joint']}'s velocity "
                f"bound by {100 * (bad['max_bound_ratio'] - 1):.2f}% at s = {bad['at_s']:.6g}",
                file=sys.stderr,
            )
        else:
            print(
                f"irb140 plan: --strict: segment {bad['index']}'s optimal profile exceeds a limit by "
                f"{100 * (bad['worst_limit_ratio'] - 1):.2g}% between its gridpoints",
                file=sys.stderr,
            )
        return 1
    return 0
